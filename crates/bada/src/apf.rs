//! The airline procedures file (`*.APF`): climb, cruise and descent speed schedules for the
//! low, average and high mass classes.

use crate::error::{BadaError, Result};
use crate::fixed::{DataLine, data_lines};
use crate::fixed::{cc_block, terminate};

/// A mass class of the APF.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MassClass {
    /// Low mass (`LO`).
    Low,
    /// Average mass (`AV`).
    Average,
    /// High mass (`HI`).
    High,
}

impl MassClass {
    /// In APF order.
    pub const ALL: [Self; 3] = [Self::Low, Self::Average, Self::High];

    /// The label of the manual.
    pub fn label(self) -> &'static str {
        match self {
            Self::Low => "LO",
            Self::Average => "AV",
            Self::High => "HI",
        }
    }
}

/// The speed schedule of one mass class.
#[derive(Clone, Debug, PartialEq)]
pub struct SpeedSchedule {
    /// Climb CAS below 10 000 ft `V_cl,1`, kt.
    pub v_cl1: f64,
    /// Climb CAS above 10 000 ft `V_cl,2`, kt.
    pub v_cl2: f64,
    /// Climb Mach `M_cl`.
    pub m_cl: f64,
    /// Cruise CAS below 10 000 ft `V_cr,1`, kt.
    pub v_cr1: f64,
    /// Cruise CAS above 10 000 ft `V_cr,2`, kt.
    pub v_cr2: f64,
    /// Cruise Mach `M_cr`.
    pub m_cr: f64,
    /// Descent Mach `M_des`.
    pub m_des: f64,
    /// Descent CAS above 10 000 ft `V_des,2`, kt.
    pub v_des2: f64,
    /// Descent CAS below 10 000 ft `V_des,1`, kt.
    pub v_des1: f64,
}

/// The contents of an APF file.
#[derive(Clone, Debug, PartialEq)]
pub struct Apf {
    /// Schedules in [`MassClass::ALL`] order.
    pub schedules: [SpeedSchedule; 3],
}

/// (first column, last column, field name) of the nine integer fields.
const FIELDS: [(usize, usize, &str); 9] = [
    (28, 30, "V_cl,1"),
    (32, 34, "V_cl,2"),
    (36, 37, "M_cl"),
    (48, 50, "V_cr,1"),
    (52, 54, "V_cr,2"),
    (56, 57, "M_cr"),
    (60, 61, "M_des"),
    (63, 65, "V_des,2"),
    (67, 69, "V_des,1"),
];

impl Apf {
    /// Parse the text of an APF file; `file` names it in errors.
    pub fn parse(file: &str, text: &str) -> Result<Self> {
        let lines = data_lines(file, text)?;
        if lines.len() < 4 {
            return Err(BadaError::File {
                file: file.into(),
                message: format!(
                    "holds {} data (CD) lines; an APF needs 4 (a header and the LO, AV and HI mass \
                     classes)",
                    lines.len()
                ),
            });
        }
        let mut schedules = Vec::with_capacity(3);
        for (class, line) in MassClass::ALL.iter().zip(&lines[1..4]) {
            schedules.push(parse_schedule(*line, *class)?);
        }
        let schedules: [SpeedSchedule; 3] = schedules
            .try_into()
            .map_err(|_| BadaError::File { file: file.into(), message: "mass classes".into() })?;
        let apf = Self { schedules };
        apf.validate(file)?;
        Ok(apf)
    }

    /// The schedule of a mass class.
    pub fn schedule(&self, class: MassClass) -> &SpeedSchedule {
        &self.schedules[class as usize]
    }

    fn validate(&self, file: &str) -> Result<()> {
        for (class, s) in MassClass::ALL.iter().zip(&self.schedules) {
            for (field, value) in [("V_cl,1", s.v_cl1), ("V_cl,2", s.v_cl2), ("M_cl", s.m_cl)] {
                if !(value > 0.0) {
                    return Err(BadaError::Inconsistent {
                        file: file.into(),
                        field: format!("{field} ({})", class.label()),
                        value,
                        message: "climb speeds must be positive".into(),
                    });
                }
            }
        }
        Ok(())
    }

    /// The APF text in the layout [`Apf::parse`] reads.
    pub fn to_text(&self, code: &str, comments: &[String]) -> String {
        let mut out = String::new();
        cc_block(&mut out, comments);
        out.push_str(&terminate(format!("CD  OPN {:<6}  open data set", code)));
        out.push('\n');
        for (class, s) in MassClass::ALL.iter().zip(&self.schedules) {
            let mach = |m: f64| format!("{:2}", (m * 100.0).round() as i64);
            let kt = |v: f64| format!("{:3}", v.round() as i64);
            let text = format!(
                "CD  {:<6}  {}{:13}{} {} {}          {} {} {}  {} {} {}",
                code,
                class.label(),
                "",
                kt(s.v_cl1),
                kt(s.v_cl2),
                mach(s.m_cl),
                kt(s.v_cr1),
                kt(s.v_cr2),
                mach(s.m_cr),
                mach(s.m_des),
                kt(s.v_des2),
                kt(s.v_des1)
            );
            out.push_str(&terminate(text));
            out.push('\n');
        }
        out.push_str("FI\n");
        out
    }
}

fn parse_schedule(line: DataLine<'_>, class: MassClass) -> Result<SpeedSchedule> {
    let label = line.text(3, 27, "mass class", class.label())?;
    if !label.split_whitespace().any(|t| t == class.label()) {
        return Err(BadaError::Field {
            file: line.file.into(),
            line: line.number,
            first: 3,
            last: 27,
            field: "mass class".into(),
            expected: format!("the label {}", class.label()),
            found: format!("{label:?}"),
        });
    }
    let mut v = [0.0; 9];
    for (slot, (first, last, name)) in v.iter_mut().zip(FIELDS) {
        *slot = f64::from(line.integer(first, last, name)?);
    }
    // Every column around the fields must be blank, or a speed shifted by one column would
    // be read with a digit lost (M_cl 78 read as 7).
    for (first, last) in
        [(27, 27), (31, 31), (35, 35), (38, 47), (51, 51), (55, 55), (58, 59), (62, 62), (66, 66)]
    {
        line.blank(first, last, "the separator between speeds")?;
    }
    line.terminated(69)?;
    Ok(SpeedSchedule {
        v_cl1: v[0],
        v_cl2: v[1],
        m_cl: v[2] / 100.0,
        v_cr1: v[3],
        v_cr2: v[4],
        m_cr: v[5] / 100.0,
        m_des: v[6] / 100.0,
        v_des2: v[7],
        v_des1: v[8],
    })
}
