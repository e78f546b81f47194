//! The open A320 data set bundled with the workspace, compiled into the crate so that it is
//! available without a model directory.

use crate::{Aircraft, Apf, Gpf, Opf, Result, Synonyms};

/// Name shown in errors and reports for the bundled data set.
pub const BUNDLED_NAME: &str = "bundled open-a320";

const OPF: &str = include_str!("../../../fixtures/aircraft/open-a320/A320__.OPF");
const APF: &str = include_str!("../../../fixtures/aircraft/open-a320/A320__.APF");
const GPF: &str = include_str!("../../../fixtures/aircraft/open-a320/BADA.GPF");
const SYNONYM: &str = include_str!("../../../fixtures/aircraft/open-a320/SYNONYM.NEW");

/// The bundled open A320 (our own data set in BADA 3 format, not EUROCONTROL data; see
/// `fixtures/aircraft/open-a320/README.md` for every coefficient's source).
pub fn open_a320() -> Result<Aircraft> {
    let opf = Opf::parse(&format!("{BUNDLED_NAME}/A320__.OPF"), OPF)?;
    let apf = Apf::parse(&format!("{BUNDLED_NAME}/A320__.APF"), APF)?;
    let gpf = Gpf::parse(&format!("{BUNDLED_NAME}/BADA.GPF"), GPF)?;
    let synonyms = Synonyms::parse(&format!("{BUNDLED_NAME}/SYNONYM.NEW"), SYNONYM)?;
    let mut aircraft = Aircraft::new(opf, apf, &gpf)?;
    aircraft.synonym = synonyms.find("A320").cloned();
    Ok(aircraft)
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_bundled_data_set_loads() {
        let aircraft = super::open_a320().expect("bundled files parse");
        assert_eq!(aircraft.opf.code, "A320__");
        assert_eq!(aircraft.synonym.map(|s| s.file), Some("A320__".to_string()));
    }
}
