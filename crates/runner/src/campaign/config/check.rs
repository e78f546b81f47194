//! The checks of the campaign file's values: ranges, choices, paths and names, each error at
//! its key's line through the TOML reporter.

use super::schema::*;
use super::{
    AirTemperature, AircraftChoice, DEFAULT_START_TIME, DEFAULT_TRACKING_Q, DEFAULT_TRACKING_R,
    FailurePolicy, FlightMode, InitialDeviation, Learning, Linearization, MeasuredInput,
    MeasurementSmoothing, ReferenceSource, StreamLearner, StreamMasses, StreamSettings, StreamType,
    ThrustEffectiveness, ThrustLimit, TransferSettings, Truth, WeatherFormat,
};
use crate::weather::route::RouteWeather;
use anyhow::Result;
use ilc_atmosphere::units::{DEG_RAD, KT_M_S};
use ilc_atmosphere::wind::{ProfileRow, WindModel, WindProfile};
use ilc_dynamics::{Course, ModelParameters};
use ilc_planner::AircraftTable;
use ilc_planner::procedure::Route;
use ilc_tomlfile::{Source, one_of};
use std::ops::Range;
use std::path::{Path, PathBuf};
use toml::Spanned;

/// The value and span of an optional table; an absent one is its default and has no span.
pub(super) fn section<T: Default>(field: Field<T>) -> (T, Option<Range<usize>>) {
    match field {
        Some(spanned) => {
            let span = spanned.span();
            (spanned.into_inner(), Some(span))
        }
        None => (T::default(), None),
    }
}

pub(super) fn finite_nonnegative(value: f64) -> bool {
    value.is_finite() && value >= 0.0
}

pub(super) fn positive(value: f64) -> bool {
    value.is_finite() && value > 0.0
}

/// The largest relative spread of an aircraft's thrust or drag factor in a stream: 10 %, far
/// beyond the airframes of one fleet, and with it a factor below 0 is ten standard
/// deviations away.
pub(super) const MAX_STREAM_FACTOR_STD: f64 = 0.1;

/// A path key's target: a file or a directory.
#[derive(Clone, Copy)]
pub(super) enum PathKind {
    File,
    Directory,
}

/// The checks of one campaign file: every error points at a key's line.
pub(super) struct Checker<'a> {
    pub(super) source: Source<'a>,
    /// The campaign file's directory, which relative paths start from.
    pub(super) base: &'a Path,
}

impl Checker<'_> {
    pub(super) fn fail(
        &self,
        span: Option<Range<usize>>,
        key: &str,
        message: String,
    ) -> anyhow::Error {
        self.source.error(span, key, message).into()
    }

    /// An optional number (its default when absent) that `ok` accepts.
    pub(super) fn number(
        &self,
        field: &Field<f64>,
        key: &str,
        default: f64,
        ok: impl Fn(f64) -> bool,
        expected: &str,
    ) -> Result<f64> {
        match field {
            None => Ok(default),
            Some(value) if ok(*value.get_ref()) => Ok(*value.get_ref()),
            Some(value) => Err(self.fail(
                Some(value.span()),
                key,
                format!("{}: expected {expected}", value.get_ref()),
            )),
        }
    }

    /// An optional array of numbers (its default when absent) each of which `ok` accepts; an
    /// error names the element (`key[i]`) at its line.
    pub(super) fn numbers<const N: usize>(
        &self,
        field: &Field<[Spanned<f64>; N]>,
        key: &str,
        default: [f64; N],
        ok: impl Fn(f64) -> bool,
        expected: &str,
    ) -> Result<[f64; N]> {
        let Some(values) = field else { return Ok(default) };
        if let Some((i, bad)) = values.get_ref().iter().enumerate().find(|(_, v)| !ok(*v.get_ref()))
        {
            return Err(self.fail(
                Some(bad.span()),
                &format!("{key}[{i}]"),
                format!("{}: expected {expected}", bad.get_ref()),
            ));
        }
        Ok(values.get_ref().each_ref().map(|v| *v.get_ref()))
    }

    /// `start_time`: a TOML offset date-time (`2026-01-15T07:00:00Z`, or with an offset such
    /// as `+01:00`), as the instant it names; [`DEFAULT_START_TIME`] when absent. A local
    /// date-time or a date alone names no instant and is an error.
    pub(super) fn start_time(
        &self,
        field: &Field<toml::value::Datetime>,
    ) -> Result<jiff::Timestamp> {
        let Some(value) = field else { return Ok(DEFAULT_START_TIME) };
        let text = value.get_ref().to_string();
        match value.get_ref().offset {
            Some(_) => text
                .parse()
                .map_err(|e| self.fail(Some(value.span()), "start_time", format!("{text}: {e}"))),
            None => Err(self.fail(
                Some(value.span()),
                "start_time",
                format!(
                    "{text}: expected a date and time with its UTC offset, e.g. \
                     2026-01-15T07:00:00Z (a local time names no instant)"
                ),
            )),
        }
    }

    /// A count in `min..=max`.
    pub(super) fn count(
        &self,
        value: &Spanned<usize>,
        key: &str,
        min: usize,
        max: usize,
    ) -> Result<usize> {
        let n = *value.get_ref();
        if (min..=max).contains(&n) {
            Ok(n)
        } else {
            Err(self.fail(
                Some(value.span()),
                key,
                format!("{n}: expected at least {min} and at most {max}"),
            ))
        }
    }

    /// One of the named `choices` (the first when absent) whose others are feedforward's: in
    /// reference mode (`reference_mode`) any but the first is an error, since the decision
    /// there is the reference, not `what` they are about.
    pub(super) fn feedforward_choice<T: Clone>(
        &self,
        field: &Field<String>,
        key: &str,
        choices: &[(&str, T)],
        reference_mode: bool,
        what: &str,
    ) -> Result<T> {
        let (first, default) = choices
            .first()
            .map(|(n, v)| (*n, v.clone()))
            .ok_or_else(|| self.fail(None, key, "no choices (a bug in the checks)".to_string()))?;
        let chosen = self.choice(field, key, default, choices)?;
        match field {
            Some(given) if reference_mode && given.get_ref() != first => Err(self.fail(
                Some(given.span()),
                key,
                format!(
                    "{:?}: expected {first:?} in reference mode (flight.mode = \"reference\"): \
                     the decision is the reference, not {what}",
                    given.get_ref()
                ),
            )),
            _ => Ok(chosen),
        }
    }

    /// One of the named `choices` (`default` when absent); an error lists the valid names.
    pub(super) fn choice<T: Clone>(
        &self,
        field: &Field<String>,
        key: &str,
        default: T,
        choices: &[(&str, T)],
    ) -> Result<T> {
        let Some(value) = field else { return Ok(default) };
        match choices.iter().find(|(name, _)| name == value.get_ref()) {
            Some((_, chosen)) => Ok(chosen.clone()),
            None => {
                let names: Vec<&str> = choices.iter().map(|(name, _)| *name).collect();
                Err(self.fail(
                    Some(value.span()),
                    key,
                    format!("{:?}: expected {}", value.get_ref(), one_of(&names)),
                ))
            }
        }
    }

    /// A path relative to the campaign file that must name an existing file or directory.
    pub(super) fn path(
        &self,
        value: &Spanned<String>,
        key: &str,
        kind: PathKind,
    ) -> Result<PathBuf> {
        let path = self.base.join(value.get_ref());
        let (exists, what) = match kind {
            PathKind::File => (path.is_file(), "file"),
            PathKind::Directory => (path.is_dir(), "directory"),
        };
        if exists {
            return Ok(path);
        }
        let problem =
            if path.exists() { format!("is not a {what}") } else { "does not exist".into() };
        Err(self.fail(
            Some(value.span()),
            key,
            format!(
                "{} {problem}; expected an existing {what} (relative paths start at the \
                 campaign file's directory)",
                path.display()
            ),
        ))
    }

    /// A non-blank name.
    pub(super) fn name(
        &self,
        value: &Spanned<String>,
        key: &str,
        expected: &str,
    ) -> Result<String> {
        let name = value.get_ref().trim();
        if name.is_empty() {
            return Err(self.fail(
                Some(value.span()),
                key,
                format!("expected {expected}, found an empty string"),
            ));
        }
        Ok(name.to_owned())
    }

    pub(super) fn line(&self, span: Option<Range<usize>>) -> usize {
        span.map_or(1, |s| self.source.line_of(s.start))
    }

    /// `[aircraft]` (or the table at `table`, e.g. `truth.aircraft`): an existing BADA 3
    /// directory, or the bundled data and its code; the directory and the code.
    pub(super) fn aircraft(
        &self,
        raw: Field<AircraftTable>,
        table: &str,
    ) -> Result<(Option<PathBuf>, String)> {
        let (aircraft, _) = section(raw);
        let dir_key = format!("{table}.bada_dir");
        let code_key = format!("{table}.code");
        let bada_dir = match &aircraft.bada_dir {
            Some(d) => Some(self.path(d, &dir_key, PathKind::Directory)?),
            None => None,
        };
        let aircraft_code = match &aircraft.code {
            Some(code) => {
                let name = self.name(code, &code_key, "an ICAO or file code, like \"A320\"")?;
                if bada_dir.is_none() && !crate::perf::is_bundled_code(&name) {
                    return Err(self.fail(
                        Some(code.span()),
                        &code_key,
                        format!(
                            "{name:?}: the {} data set holds only the A320; expected \"A320\", \
                                 or an {dir_key} with a BADA 3 model directory",
                            ilc_bada::bundled::BUNDLED_NAME
                        ),
                    ));
                }
                name
            }
            None => AircraftTable::DEFAULT_CODE.into(),
        };
        Ok((bada_dir, aircraft_code))
    }

    /// `[truth]`: the true aircraft's parameters, the line of `truth.mass_offset_kg` (of its
    /// table when it is absent), the `[truth.aircraft]`, if any, and the effects the nominal
    /// model lacks. A wind is resolved on `truth.course_deg` where it is given, else on the
    /// `route` of the campaign's procedure (with the span of the `procedure` key); with
    /// neither it is an error.
    pub(super) fn truth(
        &self,
        raw: Field<RawTruth>,
        route: Option<(&Route, Range<usize>)>,
        start_time: jiff::Timestamp,
    ) -> Result<Truth> {
        let (mut t, table) = section(raw);
        let truth_aircraft = match t.aircraft.take() {
            Some(raw) => {
                let (bada_dir, code) = self.aircraft(Some(raw), "truth.aircraft")?;
                Some(AircraftChoice { bada_dir, code })
            }
            None => None,
        };
        let nominal = ModelParameters::nominal();
        let factor = |field: &Field<f64>, key: &str, default: f64| {
            self.number(field, key, default, |v| v > 0.5 && v < 2.0, "a factor in (0.5, 2)")
        };
        let drag_factor = factor(&t.drag_factor, "truth.drag_factor", nominal.drag_factor)?;
        let thrust_factor = factor(&t.thrust_factor, "truth.thrust_factor", nominal.thrust_factor)?;
        let fuel_flow_factor =
            factor(&t.fuel_flow_factor, "truth.fuel_flow_factor", nominal.fuel_flow_factor)?;
        let isa_dev_k = self.number(
            &t.isa_dev_k,
            "truth.isa_dev_k",
            nominal.isa_dev_k,
            |v| v.abs() < 40.0,
            "a temperature deviation with |dT| < 40 K",
        )?;
        let mass_offset_kg = self.number(
            &t.mass_offset_kg,
            "truth.mass_offset_kg",
            nominal.mass_offset_kg,
            f64::is_finite,
            "a finite mass in kg",
        )?;
        // The line a mass that leaves the aircraft's limits is reported at (`validate_mass`):
        // the key's, else its table's.
        let mass_offset_line =
            self.line(t.mass_offset_kg.as_ref().map(Spanned::span).or(table.clone()));
        let course_deg = t
            .course_deg
            .as_ref()
            .map(|_| {
                // Present: the default is never read.
                self.number(
                    &t.course_deg,
                    "truth.course_deg",
                    f64::NAN,
                    f64::is_finite,
                    "a finite course in degrees",
                )
            })
            .transpose()?;
        let weather = match &t.weather {
            Some(raw) => {
                let raw = raw.get_ref();
                if t.wind.is_some() {
                    return Err(self.fail(
                        Some(raw.file.span()),
                        "truth.weather.file",
                        "a truth.wind profile is given too: expected one of truth.wind and \
                         [truth.weather]"
                            .into(),
                    ));
                }
                if let Some(course) = &t.course_deg {
                    return Err(self.fail(
                        Some(course.span()),
                        "truth.course_deg",
                        "the weather's wind is met along the route's positions and resolved on \
                         its legs: expected no truth.course_deg with [truth.weather]"
                            .into(),
                    ));
                }
                Some(self.weather(
                    raw,
                    "truth.weather",
                    route.as_ref().map(|(r, _)| *r),
                    start_time,
                )?)
            }
            None => None,
        };
        let wind = match (&weather, &t.wind) {
            (Some(weather), _) => WindModel::AlongTrack(weather.wind.clone()),
            (None, Some(rows)) if !rows.get_ref().is_empty() => {
                let mut profile = Vec::with_capacity(rows.get_ref().len());
                for (i, row) in rows.get_ref().iter().enumerate() {
                    let r = row.get_ref();
                    let key = |name: &str| format!("truth.wind[{i}].{name}");
                    let check = |value: &Spanned<f64>, name: &str, ok: bool, expected: &str| {
                        if ok {
                            Ok(*value.get_ref())
                        } else {
                            Err(self.fail(
                                Some(value.span()),
                                &key(name),
                                format!("{}: expected {expected}", value.get_ref()),
                            ))
                        }
                    };
                    let alt_m = check(
                        &r.alt_m,
                        "alt_m",
                        r.alt_m.get_ref().is_finite(),
                        "a finite altitude in m",
                    )?;
                    if let Some(previous) = profile.last().map(|p: &ProfileRow| p.alt_m)
                        && !(alt_m > previous)
                    {
                        return Err(self.fail(
                            Some(r.alt_m.span()),
                            &key("alt_m"),
                            format!(
                                "{alt_m}: expected an altitude above the previous row's \
                                 {previous} m (rows in increasing altitude)"
                            ),
                        ));
                    }
                    let speed_kt = check(
                        &r.speed_kt,
                        "speed_kt",
                        finite_nonnegative(*r.speed_kt.get_ref()),
                        "a finite speed >= 0 kt",
                    )?;
                    let from_deg = check(
                        &r.from_deg,
                        "from_deg",
                        r.from_deg.get_ref().is_finite(),
                        "a finite direction in degrees",
                    )?;
                    profile.push(ProfileRow {
                        alt_m,
                        speed_m_s: speed_kt * KT_M_S,
                        from_direction_rad: from_deg * DEG_RAD,
                    });
                }
                WindModel::Profile(
                    WindProfile::new(&profile)
                        .map_err(|e| self.fail(Some(rows.span()), "truth.wind", e.to_string()))?,
                )
            }
            _ => WindModel::default(),
        };
        let wind_scale = self.number(
            &t.wind_scale,
            "truth.wind_scale",
            1.0,
            finite_nonnegative,
            "a finite factor >= 0 on the wind profile or the weather's wind",
        )?;
        if let (Some(scale), WindModel::Calm(_)) = (&t.wind_scale, &wind) {
            return Err(self.fail(
                Some(scale.span()),
                "truth.wind_scale",
                format!(
                    "{}: there is no truth.wind or truth.weather to scale; expected a \
                     truth.wind profile or a [truth.weather] with it",
                    scale.get_ref()
                ),
            ));
        }
        let wind = if wind_scale == 1.0 { wind } else { wind.scaled(wind_scale) };
        let course = match (course_deg, &t.wind) {
            (Some(course_deg), _) => Course::Fixed(course_deg * DEG_RAD),
            (None, _) if matches!(wind, WindModel::Calm(_)) => nominal.course.clone(),
            (None, rows) => match route {
                Some((route, span)) => route.course().map_err(|e| {
                    self.fail(
                        Some(span),
                        "procedure",
                        format!("its route gives no course to resolve truth.wind on: {e}"),
                    )
                })?,
                None => {
                    return Err(self.fail(
                        rows.as_ref().map(Spanned::span),
                        "truth.wind",
                        "a wind is resolved on the route's course: expected a `procedure` \
                         (the wind is resolved on its legs) or a `truth.course_deg` (one \
                         course)"
                            .into(),
                    ));
                }
            },
        };
        let effects = self.truth_effects(&t)?;
        let truth = ModelParameters {
            drag_factor,
            thrust_factor,
            mass_offset_kg,
            fuel_flow_factor,
            isa_dev_k,
            temperature: weather.as_ref().and_then(|w| w.temperature.clone()),
            wind,
            course,
        };
        Ok(Truth { truth, mass_offset_line, truth_aircraft, effects, weather })
    }

    /// `[truth.weather]` or `[learning.weather]` (`key`): the weather file read (as
    /// `format`, else by its extension) and sampled along the `route`, which it needs.
    pub(super) fn weather(
        &self,
        raw: &RawWeather,
        key: &str,
        route: Option<&Route>,
        start_time: jiff::Timestamp,
    ) -> Result<RouteWeather> {
        let span = Some(raw.file.span());
        let Some(route) = route else {
            return Err(self.fail(
                span,
                &format!("{key}.file"),
                "the weather is met along the route's positions: expected a `procedure`".into(),
            ));
        };
        let path = self.path(&raw.file, &format!("{key}.file"), PathKind::File)?;
        let format = match &raw.format {
            Some(_) => self.choice(
                &raw.format,
                &format!("{key}.format"),
                WeatherFormat::Grib2,
                &[("grib2", WeatherFormat::Grib2), ("csv", WeatherFormat::Csv)],
            )?,
            None => match WeatherFormat::of_extension(&path) {
                Some(format) => format,
                None => {
                    return Err(self.fail(
                        span,
                        &format!("{key}.file"),
                        format!(
                            "{}: expected a file ending in .grib2, .grb2, .grib or .grb (GRIB2) \
                             or .csv (a table), or a {key}.format",
                            raw.file.get_ref()
                        ),
                    ));
                }
            },
        };
        let grid = match format {
            WeatherFormat::Csv => crate::weather::table::read(&path)?,
            WeatherFormat::Grib2 => crate::weather::grib::read(&path, start_time)?,
        };
        crate::weather::route::along_route(&grid, route)
    }

    /// `[learning.weather]`: the learner's forecast, read and sampled along the `route` as
    /// `[truth.weather]` is, and the learner's model parameters in it: the nominal aircraft in
    /// the forecast's wind and temperature, its wind resolved on the route's legs. The
    /// reference is planned in that model, so the reference must be planned
    /// (`reference.plan` or `reference.schedule`), and the truth must fly the route
    /// (`truth_course_deg`, the span of a `truth.course_deg`, absent): the noise floor's
    /// aircraft flies the forecast with the true wind's variation on top, on one course.
    pub(super) fn forecast(
        &self,
        raw: &Spanned<RawWeather>,
        reference: &ReferenceSource,
        truth_course_deg: Option<Range<usize>>,
        route: Option<(&Route, Range<usize>)>,
        start_time: jiff::Timestamp,
    ) -> Result<(RouteWeather, ModelParameters)> {
        let span = Some(raw.get_ref().file.span());
        if let ReferenceSource::File(path) = reference {
            return Err(self.fail(
                span,
                "learning.weather.file",
                format!(
                    "the reference is planned in the forecast, and reference.file = {} was \
                     planned before it: expected reference.plan or reference.schedule (a \
                     planner configuration)",
                    path.display()
                ),
            ));
        }
        if let Some(course) = truth_course_deg {
            return Err(self.fail(
                Some(course),
                "truth.course_deg",
                "the forecast is met along the route's positions and resolved on its legs, \
                 and so is the true wind: expected no truth.course_deg with [learning.weather]"
                    .into(),
            ));
        }
        let Some((route, procedure_span)) = route else {
            return Err(self.fail(
                span,
                "learning.weather.file",
                "the forecast is met along the route's positions: expected a `procedure`".into(),
            ));
        };
        let weather = self.weather(raw.get_ref(), "learning.weather", Some(route), start_time)?;
        let course = route.course().map_err(|e| {
            self.fail(
                Some(procedure_span),
                "procedure",
                format!("its route gives no course to resolve the forecast's wind on: {e}"),
            )
        })?;
        let params = ModelParameters {
            wind: WindModel::AlongTrack(weather.wind.clone()),
            temperature: weather.temperature.clone(),
            course,
            ..ModelParameters::nominal()
        };
        Ok((weather, params))
    }

    /// The `[truth]` keys of the effects the nominal model lacks (ilc-sim's `TruthEffects`):
    /// each off when absent.
    fn truth_effects(&self, t: &RawTruth) -> Result<ilc_sim::TruthEffects> {
        let none = ilc_sim::TruthEffects::none();
        let thrust_mach_lapse = self.number(
            &t.thrust_mach_lapse,
            "truth.thrust_mach_lapse",
            none.thrust_mach_lapse,
            |v| (0.0..1.0).contains(&v),
            "a lapse k_M in [0, 1) per unit Mach",
        )?;
        // Absent is no drag rise; the default of `number` is then never read.
        let drag_rise_mach = t
            .drag_rise_mach
            .as_ref()
            .map(|_| {
                self.number(
                    &t.drag_rise_mach,
                    "truth.drag_rise_mach",
                    f64::NAN,
                    |v| v > 0.0 && v < 1.0,
                    "a critical Mach number in (0, 1)",
                )
            })
            .transpose()?;
        let drag_rise_factor = self.number(
            &t.drag_rise_factor,
            "truth.drag_rise_factor",
            none.drag_rise_factor,
            finite_nonnegative,
            "a finite factor >= 0",
        )?;
        let spool_time_constant_s = self.number(
            &t.spool_time_constant_s,
            "truth.spool_time_constant_s",
            none.spool_time_constant_s,
            finite_nonnegative,
            "a finite time constant >= 0 s",
        )?;
        Ok(ilc_sim::TruthEffects {
            thrust_mach_lapse,
            drag_rise_mach,
            drag_rise_factor,
            spool_time_constant_s,
        })
    }

    pub(super) fn noise(&self, raw: Field<RawNoise>) -> Result<ilc_sim::NoiseSettings> {
        let (n, _) = section(raw);
        let expected = "a finite number >= 0";
        let std = |field: &Field<f64>, key: &str| {
            self.number(field, key, 0.0, finite_nonnegative, expected)
        };
        Ok(ilc_sim::NoiseSettings {
            gust_accel_std_m_s2: std(&n.gust_accel_std_m_s2, "noise.gust_accel_std_m_s2")?,
            gust_turn_std_rad_s: std(&n.gust_turn_std_rad_s, "noise.gust_turn_std_rad_s")?,
            gust_time_constant_s: std(&n.gust_time_constant_s, "noise.gust_time_constant_s")?,
            measurement_std: self.numbers(
                &n.measurement_std,
                "noise.measurement_std",
                [0.0; 5],
                finite_nonnegative,
                expected,
            )?,
            isa_dev_std_k: std(&n.isa_dev_std_k, "noise.isa_dev_std_k")?,
            wind_scale_std: std(&n.wind_scale_std, "noise.wind_scale_std")?,
            initial_state_std: self.numbers(
                &n.initial_state_std,
                "noise.initial_state_std",
                [0.0; 5],
                finite_nonnegative,
                expected,
            )?,
            temperature_std_k: std(&n.temperature_std_k, "noise.temperature_std_k")?,
            wind_std_m_s: std(&n.wind_std_m_s, "noise.wind_std_m_s")?,
        })
    }

    /// `[drift]`: standard deviations >= 0 and trends finite, per flight.
    pub(super) fn drift(&self, raw: Field<RawDrift>) -> Result<ilc_sim::DriftSettings> {
        let (d, _) = section(raw);
        let std = |field: &Field<f64>, key: &str| {
            self.number(field, key, 0.0, finite_nonnegative, "a finite number >= 0")
        };
        let trend = |field: &Field<f64>, key: &str| {
            self.number(field, key, 0.0, f64::is_finite, "a finite number")
        };
        Ok(ilc_sim::DriftSettings {
            wind_scale_std: std(&d.wind_scale_std, "drift.wind_scale_std")?,
            wind_scale_trend: trend(&d.wind_scale_trend, "drift.wind_scale_trend")?,
            wind_direction_std_rad: std(&d.wind_direction_std_deg, "drift.wind_direction_std_deg")?
                * DEG_RAD,
            wind_direction_trend_rad: trend(
                &d.wind_direction_trend_deg,
                "drift.wind_direction_trend_deg",
            )? * DEG_RAD,
            isa_dev_std_k: std(&d.isa_dev_std_k, "drift.isa_dev_std_k")?,
            isa_dev_trend_k: trend(&d.isa_dev_trend_k, "drift.isa_dev_trend_k")?,
        })
    }

    pub(super) fn hard_limits(&self, raw: Field<RawHardLimits>) -> Result<ilc_sim::HardLimits> {
        use ilc_sim::hard_limits as d;
        let (h, _) = section(raw);
        let margin = "a finite number >= 0";
        // A value given in `unit` (SI times `unit`), or the SI default untouched.
        let value = |field: &Field<f64>,
                     key: &str,
                     default_si: f64,
                     unit: f64,
                     ok: fn(f64) -> bool,
                     expected: &str|
         -> Result<Option<f64>> {
            Ok(Some(match field {
                None => default_si,
                Some(_) => self.number(field, key, f64::NAN, ok, expected)? * unit,
            }))
        };
        let mut limits = ilc_sim::HardLimits {
            stall_speed_factor: value(
                &h.stall_speed_factor,
                "hard_limits.stall_speed_factor",
                d::DEFAULT_STALL_SPEED_FACTOR,
                1.0,
                positive,
                "a finite number > 0",
            )?,
            dive_cas_margin_m_s: value(
                &h.dive_cas_margin_kt,
                "hard_limits.dive_cas_margin_kt",
                d::DEFAULT_DIVE_CAS_MARGIN_M_S,
                KT_M_S,
                finite_nonnegative,
                margin,
            )?,
            dive_mach_margin: value(
                &h.dive_mach_margin,
                "hard_limits.dive_mach_margin",
                d::DEFAULT_DIVE_MACH_MARGIN,
                1.0,
                finite_nonnegative,
                margin,
            )?,
            altitude_floor_m: value(
                &h.altitude_floor_m,
                "hard_limits.altitude_floor_m",
                d::DEFAULT_ALTITUDE_FLOOR_M,
                1.0,
                f64::is_finite,
                "a finite altitude in m",
            )?,
            altitude_ceiling_margin_m: value(
                &h.altitude_ceiling_margin_m,
                "hard_limits.altitude_ceiling_margin_m",
                d::DEFAULT_ALTITUDE_CEILING_MARGIN_M,
                1.0,
                finite_nonnegative,
                margin,
            )?,
            path_angle_max_rad: value(
                &h.path_angle_max_deg,
                "hard_limits.path_angle_max_deg",
                d::DEFAULT_PATH_ANGLE_MAX_RAD,
                DEG_RAD,
                |v| v > 0.0 && v <= 90.0,
                "an angle in (0, 90] degrees",
            )?,
        };
        for name in h.off.iter().flat_map(|off| off.get_ref()) {
            let slot = match name.get_ref().as_str() {
                "stall" => &mut limits.stall_speed_factor,
                "dive_cas" => &mut limits.dive_cas_margin_m_s,
                "dive_mach" => &mut limits.dive_mach_margin,
                "altitude_floor" => &mut limits.altitude_floor_m,
                "altitude_ceiling" => &mut limits.altitude_ceiling_margin_m,
                "path_angle" => &mut limits.path_angle_max_rad,
                other => {
                    return Err(self.fail(
                        Some(name.span()),
                        "hard_limits.off",
                        format!("{other:?}: expected names of {}", one_of(&HARD_LIMIT_NAMES)),
                    ));
                }
            };
            *slot = None;
        }
        Ok(limits)
    }

    /// `[learning]`; `gate_varies` (some `noise.initial_state_std` is not zero) sets the
    /// default of `learning.initial_deviation`, `reference_mode` those of
    /// `learning.measured_input` and `learning.speed_margin_prior_flights`.
    pub(super) fn learning(
        &self,
        raw: Field<RawLearning>,
        gate_varies: bool,
        reference_mode: bool,
        stream: bool,
    ) -> Result<Learning> {
        let (l, _) = section(raw);
        use ilc_update::{Difference, Formulation, Norm};
        // Reference mode measures the applied input by default: there the engine clips the
        // controller's answer to the gusts, which the closed loop's estimate would keep.
        let measured_input = self.choice(
            &l.measured_input,
            "learning.measured_input",
            if reference_mode { MeasuredInput::Applied } else { MeasuredInput::Commanded },
            &[("commanded", MeasuredInput::Commanded), ("applied", MeasuredInput::Applied)],
        )?;
        let initial_deviation = self.choice(
            &l.initial_deviation,
            "learning.initial_deviation",
            if gate_varies { InitialDeviation::Measured } else { InitialDeviation::Ignored },
            &[("measured", InitialDeviation::Measured), ("ignored", InitialDeviation::Ignored)],
        )?;
        let norm = self.choice(
            &l.norm,
            "learning.norm",
            Norm::L2,
            &[("l1", Norm::L1), ("l2", Norm::L2), ("linf", Norm::Linf)],
        )?;
        let difference = self.choice(
            &l.difference,
            "learning.difference",
            Difference::First,
            &[
                ("identity", Difference::Identity),
                ("first", Difference::First),
                ("second", Difference::Second),
            ],
        )?;
        let formulation = self.choice(
            &l.formulation,
            "learning.formulation",
            Formulation::Sparse,
            &[("sparse", Formulation::Sparse), ("condensed", Formulation::Condensed)],
        )?;
        let alpha = self.number(
            &l.alpha,
            "learning.alpha",
            0.0,
            finite_nonnegative,
            "a finite number >= 0",
        )?;
        let scales = "a finite number > 0";
        let state_weight = self.numbers(
            &l.state_weight,
            "learning.state_weight",
            DEFAULT_STATE_WEIGHT,
            finite_nonnegative,
            "a finite number >= 0",
        )?;
        if let Some(weights) = &l.state_weight
            && state_weight.iter().all(|w| *w == 0.0)
        {
            return Err(self.fail(
                Some(weights.span()),
                "learning.state_weight",
                format!("{state_weight:?}: expected at least one weight > 0"),
            ));
        }
        // Eq. (13)'s Omega over flights: constant, or geometric from the ratio down to the
        // floor (both keys together).
        let in_unit = |v: f64| v > 0.0 && v <= 1.0;
        let unit = "a number in (0, 1]";
        let ratio = self.number(
            &l.omega_schedule_ratio,
            "learning.omega_schedule_ratio",
            1.0,
            in_unit,
            unit,
        )?;
        let floor = self.number(
            &l.omega_schedule_floor,
            "learning.omega_schedule_floor",
            1.0,
            in_unit,
            unit,
        )?;
        let omega_schedule = match (&l.omega_schedule_ratio, &l.omega_schedule_floor) {
            (None, None) => ilc_estimation::OmegaSchedule::Constant,
            (Some(_), Some(_)) => ilc_estimation::OmegaSchedule::Geometric { ratio, floor },
            (Some(given), None) | (None, Some(given)) => {
                return Err(self.fail(
                    Some(given.span()),
                    if l.omega_schedule_ratio.is_some() {
                        "learning.omega_schedule_ratio"
                    } else {
                        "learning.omega_schedule_floor"
                    },
                    "expected learning.omega_schedule_ratio and learning.omega_schedule_floor \
                     together (a geometric schedule of Omega)"
                        .to_string(),
                ));
            }
        };
        let model_error = self.number(
            &l.model_error,
            "learning.model_error",
            0.0,
            |v| (0.0..=1.0).contains(&v),
            "a relative error in [0, 1]",
        )?;
        let thrust_effectiveness = self.feedforward_choice(
            &l.thrust_effectiveness,
            "learning.thrust_effectiveness",
            &[
                ("model", ThrustEffectiveness::Model),
                ("identified", ThrustEffectiveness::Identified),
            ],
            reference_mode,
            "the thrust",
        )?;
        // Re-linearised by default; along the reference in a stream, which does not carry
        // the estimated trajectory from one aircraft to the next.
        let linearization = self.choice(
            &l.linearization,
            "learning.linearization",
            if stream { Linearization::Reference } else { Linearization::Estimated },
            &[("reference", Linearization::Reference), ("estimated", Linearization::Estimated)],
        )?;
        let air_temperature = self.choice(
            &l.air_temperature,
            "learning.air_temperature",
            AirTemperature::Measured,
            &[("measured", AirTemperature::Measured), ("model", AirTemperature::Model)],
        )?;
        let thrust_limit = self.choice(
            &l.thrust_limit,
            "learning.thrust_limit",
            ThrustLimit::Learned,
            &[("learned", ThrustLimit::Learned), ("model", ThrustLimit::Model)],
        )?;
        let temperature_std_k = self.numbers(
            &l.temperature_std_k,
            "learning.temperature_std_k",
            DEFAULT_TEMPERATURE_STD_K,
            positive,
            "a finite number > 0",
        )?;
        let speed_margin_sigma = self.number(
            &l.speed_margin_sigma,
            "learning.speed_margin_sigma",
            DEFAULT_SPEED_MARGIN_SIGMA,
            finite_nonnegative,
            "a finite number >= 0",
        )?;
        // Pooled (the default) with nu0 prior flights, or the larger of the two spreads.
        let pooled = self.choice(
            &l.speed_margin_spread,
            "learning.speed_margin_spread",
            true,
            &[("pooled", true), ("larger", false)],
        )?;
        let speed_margin_prior_flights = match (&l.speed_margin_prior_flights, pooled) {
            (Some(value), false) => {
                return Err(self.fail(
                    Some(value.span()),
                    "learning.speed_margin_prior_flights",
                    format!(
                        "{}: pools the margin's spreads, which learning.speed_margin_spread = \
                         \"larger\" does not",
                        value.get_ref()
                    ),
                ));
            }
            (_, false) => None,
            (field, true) => Some(self.number(
                field,
                "learning.speed_margin_prior_flights",
                if reference_mode {
                    DEFAULT_SPEED_MARGIN_PRIOR_FLIGHTS_REFERENCE
                } else {
                    DEFAULT_SPEED_MARGIN_PRIOR_FLIGHTS
                },
                |v| v.is_finite() && v > 0.0,
                "a finite number of flights > 0",
            )?),
        };
        let measurement_cutoff_s = self.number(
            &l.measurement_cutoff_s,
            "learning.measurement_cutoff_s",
            DEFAULT_MEASUREMENT_CUTOFF_S,
            finite_nonnegative,
            "a finite period >= 0 s (0: no smoothing)",
        )?;
        let measurement_smoothing = self.choice(
            &l.measurement_smoothing,
            "learning.measurement_smoothing",
            MeasurementSmoothing::Measurement,
            &[
                ("innovation", MeasurementSmoothing::Innovation),
                ("measurement", MeasurementSmoothing::Measurement),
            ],
        )?;
        if let Some(value) = &l.measurement_smoothing
            && measurement_cutoff_s == 0.0
        {
            return Err(self.fail(
                Some(value.span()),
                "learning.measurement_smoothing",
                format!(
                    "{:?}: chooses what the measurement smoother smooths, and \
                     learning.measurement_cutoff_s = 0 turns it off (set a cutoff or leave \
                     this key out)",
                    value.get_ref()
                ),
            ));
        }
        Ok(Learning {
            measurement_cutoff_s,
            measurement_smoothing,
            air_temperature,
            thrust_limit,
            temperature_std_k,
            speed_margin_sigma,
            speed_margin_prior_flights,
            thrust_effectiveness,
            linearization,
            omega_schedule,
            initial_deviation,
            measured_input,
            model_error,
            update: ilc_update::UpdateSettings {
                norm,
                alpha,
                difference,
                formulation,
                ..ilc_update::UpdateSettings::default()
            },
            state_scale: self.numbers(
                &l.state_scale,
                "learning.state_scale",
                DEFAULT_STATE_SCALE,
                positive,
                scales,
            )?,
            state_weight,
            input_scale: self.numbers(
                &l.input_scale,
                "learning.input_scale",
                DEFAULT_INPUT_SCALE,
                positive,
                scales,
            )?,
            p0_std: self.numbers(&l.p0_std, "learning.p0_std", DEFAULT_P0_STD, positive, scales)?,
            omega_std: self.numbers(
                &l.omega_std,
                "learning.omega_std",
                DEFAULT_OMEGA_STD,
                positive,
                scales,
            )?,
            kalman_measurement_std: self.numbers(
                &l.kalman_measurement_std,
                "learning.kalman_measurement_std",
                DEFAULT_KALMAN_MEASUREMENT_STD,
                positive,
                scales,
            )?,
        })
    }

    pub(super) fn flight(&self, raw: Field<RawFlight>) -> Result<(FlightMode, FailurePolicy)> {
        let (fl, _) = section(raw);
        // The tracking weights are checked in either mode: a bad value is a mistake even
        // where it is not used.
        let q = self.numbers(
            &fl.tracking_q,
            "flight.tracking_q",
            DEFAULT_TRACKING_Q,
            finite_nonnegative,
            "a finite number >= 0",
        )?;
        let r = self.numbers(
            &fl.tracking_r,
            "flight.tracking_r",
            DEFAULT_TRACKING_R,
            positive,
            "a finite number > 0",
        )?;
        let mode = self.choice(
            &fl.mode,
            "flight.mode",
            FlightMode::Feedforward,
            &[
                ("feedforward", FlightMode::Feedforward),
                ("reference", FlightMode::Reference { q, r }),
            ],
        )?;
        let on_failure = self.choice(
            &fl.on_failure,
            "flight.on_failure",
            FailurePolicy::KeepLastGoodInput,
            &[("keep_input", FailurePolicy::KeepLastGoodInput), ("abort", FailurePolicy::Abort)],
        )?;
        Ok((mode, on_failure))
    }

    pub(super) fn reference(&self, raw: &Spanned<RawReference>) -> Result<ReferenceSource> {
        let r = raw.get_ref();
        let given: Vec<(&str, &Spanned<String>)> =
            [("file", &r.file), ("plan", &r.plan), ("schedule", &r.schedule)]
                .into_iter()
                .filter_map(|(name, value)| value.as_ref().map(|v| (name, v)))
                .collect();
        let [(name, value)] = given.as_slice() else {
            let found: Vec<String> = given.iter().map(|(name, _)| format!("`{name}`")).collect();
            return Err(self.fail(
                Some(raw.span()),
                "reference",
                format!(
                    "expected exactly one of `file` (a reference JSON), `plan` (a planner \
                     configuration, planned) and `schedule` (a planner configuration, flown by \
                     the APF schedule); found {}",
                    if found.is_empty() { "none".to_owned() } else { found.join(" and ") }
                ),
            ));
        };
        let path = self.path(value, &format!("reference.{name}"), PathKind::File)?;
        Ok(match *name {
            "file" => ReferenceSource::File(path),
            "plan" => ReferenceSource::Plan(path),
            _ => ReferenceSource::Schedule(path),
        })
    }

    /// `[stream]`, if the file has one: the masses (exactly one of `mass_kg = [min, max]`
    /// and `masses_kg`, one per flight), the spreads of the truth around the fleet's, the
    /// load sheet's error, the learners, and the types (`codes` and `[[stream.types]]`;
    /// `aircraft` is the campaign's `(bada_dir, code)`, the first type). A stream plans each
    /// aircraft's reference, so `[reference]` must be a `plan`; the learning options that
    /// keep state along one aircraft's reference are not carried from one aircraft to the
    /// next yet, and are refused with the key to change.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn stream(
        &self,
        raw: Field<RawStream>,
        flights: usize,
        raw_reference: &Spanned<RawReference>,
        reference: &ReferenceSource,
        learning: &Learning,
        mode: &FlightMode,
        aircraft: (&Option<PathBuf>, &str),
        truth_aircraft: Option<&AircraftChoice>,
    ) -> Result<Option<StreamSettings>> {
        let Some(raw) = raw else { return Ok(None) };
        let span = raw.span();
        let mut s = raw.into_inner();
        let (masses, masses_span) = match (&s.mass_kg, &s.masses_kg) {
            (Some(range), None) => {
                let [min_kg, max_kg] = self.mass_range(range, "stream.mass_kg")?;
                (StreamMasses::Uniform { min_kg, max_kg }, range.span())
            }
            (None, Some(listed)) => {
                let values = listed.get_ref();
                if values.len() != flights {
                    return Err(self.fail(
                        Some(listed.span()),
                        "stream.masses_kg",
                        format!(
                            "{} masses: expected one per flight ({flights}, `flights`)",
                            values.len()
                        ),
                    ));
                }
                let masses = values
                    .iter()
                    .enumerate()
                    .map(|(i, v)| self.take_off_mass(v, &format!("stream.masses_kg[{i}]")))
                    .collect::<Result<Vec<f64>>>()?;
                (StreamMasses::Listed(masses), listed.span())
            }
            (range, listed) => {
                return Err(self.fail(
                    Some(span),
                    "stream",
                    format!(
                        "expected exactly one of `mass_kg = [min, max]` (drawn per aircraft) \
                         and `masses_kg = [...]` (one per flight); found {}",
                        if range.is_some() && listed.is_some() { "both" } else { "neither" }
                    ),
                ));
            }
        };
        let spread = |field: &Field<f64>, key: &str| {
            self.number(
                field,
                key,
                0.0,
                |v| (0.0..=MAX_STREAM_FACTOR_STD).contains(&v),
                &format!("a relative spread in [0, {MAX_STREAM_FACTOR_STD}]"),
            )
        };
        let thrust_factor_std = spread(&s.thrust_factor_std, "stream.thrust_factor_std")?;
        let drag_factor_std = spread(&s.drag_factor_std, "stream.drag_factor_std")?;
        let load_sheet_error_kg = self.number(
            &s.load_sheet_error_kg,
            "stream.load_sheet_error_kg",
            0.0,
            finite_nonnegative,
            "a std of the load sheet's mass error in kg, at least 0",
        )?;
        let names: Vec<&str> = StreamLearner::ALL.iter().map(|l| l.name()).collect();
        let learners: Vec<StreamLearner> = match &s.learners {
            // Every learner the flight mode allows (`transfer` flies feedforward only).
            None => StreamLearner::ALL
                .into_iter()
                .filter(|l| {
                    *l != StreamLearner::Transfer || matches!(mode, FlightMode::Feedforward)
                })
                .collect(),
            Some(listed) => {
                let mut chosen = Vec::new();
                for value in listed.get_ref() {
                    let Some(learner) =
                        StreamLearner::ALL.into_iter().find(|l| l.name() == value.get_ref())
                    else {
                        return Err(self.fail(
                            Some(value.span()),
                            "stream.learners",
                            format!("{:?}: expected {}", value.get_ref(), one_of(&names)),
                        ));
                    };
                    if chosen.contains(&learner) {
                        return Err(self.fail(
                            Some(value.span()),
                            "stream.learners",
                            format!("{:?} is listed twice", value.get_ref()),
                        ));
                    }
                    chosen.push(learner);
                }
                if chosen.is_empty() {
                    return Err(self.fail(
                        Some(listed.span()),
                        "stream.learners",
                        format!("[]: expected at least one of {}", one_of(&names)),
                    ));
                }
                // Reported in one order whatever the file's.
                StreamLearner::ALL.into_iter().filter(|l| chosen.contains(l)).collect()
            }
        };
        if !matches!(reference, ReferenceSource::Plan(_)) {
            return Err(self.fail(
                Some(raw_reference.span()),
                "reference",
                "a stream plans each aircraft's own climb: expected `plan` (a planner \
                 configuration)"
                    .to_owned(),
            ));
        }
        // The options whose state lies along one aircraft's reference, which a stream does
        // not carry to the next aircraft yet.
        let refused = [
            (
                learning.thrust_effectiveness == ThrustEffectiveness::Identified,
                "learning.thrust_effectiveness = \"identified\"",
                "\"model\"",
            ),
            (
                learning.linearization == Linearization::Estimated,
                "learning.linearization = \"estimated\"",
                "\"reference\"",
            ),
        ];
        if let Some((_, option, expected)) = refused.iter().find(|(on, ..)| *on) {
            return Err(self.fail(
                Some(span),
                "stream",
                format!(
                    "{option} is not carried from one aircraft of a stream to the next: \
                     expected {expected} in a stream"
                ),
            ));
        }
        if learners.contains(&StreamLearner::Transfer)
            && matches!(mode, FlightMode::Reference { .. })
        {
            return Err(self.fail(
                Some(span),
                "stream.learners",
                "\"transfer\" flies feedforward (its fleet force error is a thrust on the \
                 input): expected `flight.mode = \"feedforward\"`, or no \"transfer\""
                    .to_owned(),
            ));
        }
        let transfer = self.transfer(s.transfer.take())?;
        let masses_line = self.line(Some(masses_span));
        let (types, type_of) = self.stream_types(
            &mut s,
            span,
            flights,
            (&masses, masses_line),
            aircraft,
            truth_aircraft,
        )?;
        Ok(Some(StreamSettings {
            masses,
            thrust_factor_std,
            drag_factor_std,
            load_sheet_error_kg,
            learners,
            transfer,
            types,
            type_of,
        }))
    }

    /// A take-off mass, kg, above 0.
    fn take_off_mass(&self, value: &Spanned<f64>, key: &str) -> Result<f64> {
        let v = *value.get_ref();
        if positive(v) {
            return Ok(v);
        }
        Err(self.fail(
            Some(value.span()),
            key,
            format!("{v}: expected a take-off mass in kg above 0"),
        ))
    }

    /// A range of take-off masses `[min, max]`, kg, with `min <= max`, at `key`.
    fn mass_range(&self, range: &Spanned<[Spanned<f64>; 2]>, key: &str) -> Result<[f64; 2]> {
        let [min, max] = range.get_ref();
        let min_kg = self.take_off_mass(min, &format!("{key}[0]"))?;
        let max_kg = self.take_off_mass(max, &format!("{key}[1]"))?;
        if max_kg < min_kg {
            return Err(self.fail(
                Some(range.span()),
                key,
                format!("[{min_kg}, {max_kg}]: expected [min, max] with min <= max"),
            ));
        }
        Ok([min_kg, max_kg])
    }

    /// A stream's types and each flight's: the campaign's `aircraft` first, then every
    /// `[[stream.types]]` (a code of its own, not the campaign's, each once; its BADA
    /// directory, by default the campaign's; its own plan, if any; its mass range exactly
    /// where the masses are drawn), and `codes`, one per flight, each a type's code. A mixed
    /// stream's truth is each type's own data set, so `[truth.aircraft]` is refused.
    fn stream_types(
        &self,
        s: &mut RawStream,
        span: Range<usize>,
        flights: usize,
        (masses, masses_line): (&StreamMasses, usize),
        (bada_dir, code): (&Option<PathBuf>, &str),
        truth_aircraft: Option<&AircraftChoice>,
    ) -> Result<(Vec<StreamType>, Vec<usize>)> {
        let range = match masses {
            StreamMasses::Uniform { min_kg, max_kg } => Some([*min_kg, *max_kg]),
            StreamMasses::Listed(_) => None,
        };
        let own = StreamType {
            code: code.to_owned(),
            bada_dir: bada_dir.clone(),
            plan: None,
            mass_kg: range,
            line: masses_line,
        };
        let mut types = vec![own];
        let listed = s.types.take().map(Spanned::into_inner).unwrap_or_default();
        for (i, raw) in listed.into_iter().enumerate() {
            let table_span = raw.span();
            let raw = raw.into_inner();
            let key = |k: &str| format!("stream.types[{i}].{k}");
            let (dir, name) = match (&raw.bada_dir, bada_dir) {
                // The campaign's directory.
                (None, Some(dir)) => (
                    Some(dir.clone()),
                    self.name(&raw.code, &key("code"), "an ICAO or file code, like \"J2M\"")?,
                ),
                _ => {
                    let table = AircraftTable {
                        bada_dir: raw.bada_dir.clone(),
                        code: Some(raw.code.clone()),
                    };
                    let table = Some(Spanned::new(table_span.clone(), table));
                    self.aircraft(table, &format!("stream.types[{i}]"))?
                }
            };
            if types.iter().any(|t| t.code.eq_ignore_ascii_case(&name)) {
                let first = if name.eq_ignore_ascii_case(code) {
                    "the campaign's `aircraft.code`".to_owned()
                } else {
                    "an earlier type".to_owned()
                };
                return Err(self.fail(
                    Some(raw.code.span()),
                    &key("code"),
                    format!("{name:?} is {first}: expected each type once"),
                ));
            }
            let plan = match &raw.plan {
                Some(p) => Some(self.path(p, &key("plan"), PathKind::File)?),
                None => None,
            };
            let mass_kg = match (&raw.mass_kg, range) {
                (Some(value), Some(_)) => Some(self.mass_range(value, &key("mass_kg"))?),
                (None, Some(_)) => {
                    return Err(self.fail(
                        Some(table_span),
                        &key("mass_kg"),
                        format!(
                            "missing: the stream draws each aircraft's mass in its type's range \
                             (`stream.mass_kg` is {code}'s); expected `mass_kg = [min, max]` \
                             for {name}"
                        ),
                    ));
                }
                (Some(value), None) => {
                    return Err(self.fail(
                        Some(value.span()),
                        &key("mass_kg"),
                        "`stream.masses_kg` lists every aircraft's mass: expected no type's \
                         `mass_kg`"
                            .to_owned(),
                    ));
                }
                (None, None) => None,
            };
            let line = self.line(Some(raw.mass_kg.as_ref().map_or(table_span, |m| m.span())));
            types.push(StreamType { code: name, bada_dir: dir, plan, mass_kg, line });
        }
        let Some(codes) = s.codes.take() else {
            if types.len() > 1 {
                return Err(self.fail(
                    Some(span),
                    "stream.codes",
                    "missing: `[[stream.types]]` are flown where `stream.codes` names them, \
                     one code per flight"
                        .to_owned(),
                ));
            }
            return Ok((types, vec![0; flights]));
        };
        let codes_span = codes.span();
        let codes = codes.into_inner();
        if codes.len() != flights {
            return Err(self.fail(
                Some(codes_span),
                "stream.codes",
                format!(
                    "{} codes for {flights} flights: expected one per flight (`flights`)",
                    codes.len()
                ),
            ));
        }
        let known: Vec<&str> = types.iter().map(|t| t.code.as_str()).collect();
        let type_of = codes
            .iter()
            .enumerate()
            .map(|(i, c)| {
                let name = c.get_ref().trim();
                types.iter().position(|t| t.code.eq_ignore_ascii_case(name)).ok_or_else(|| {
                    self.fail(
                        Some(c.span()),
                        &format!("stream.codes[{i}]"),
                        format!(
                            "{name:?}: expected {} (`aircraft.code`, or a `[[stream.types]]`'s \
                             code)",
                            one_of(&known)
                        ),
                    )
                })
            })
            .collect::<Result<Vec<usize>>>()?;
        if let Some(truth) = truth_aircraft.filter(|_| type_of.iter().any(|&t| t != 0)) {
            return Err(self.fail(
                Some(codes_span),
                "stream.codes",
                format!(
                    "a mixed stream's truth is each type's own data set: expected no \
                     `[truth.aircraft]` ({:?}) with more than one type",
                    truth.code
                ),
            ));
        }
        Ok((types, type_of))
    }

    /// `[stream.transfer]`: every std finite and positive, the drifts at least 0.
    fn transfer(&self, raw: Field<RawTransfer>) -> Result<TransferSettings> {
        let (t, _) = section(raw);
        let d = TransferSettings::default();
        let std = |field: &Field<f64>, key: &str, default: f64, unit: &str| {
            self.number(field, key, default, positive, &format!("a std above 0, {unit}"))
        };
        let drift = |field: &Field<f64>, key: &str, default: f64, unit: &str| {
            self.number(field, key, default, finite_nonnegative, &format!("a std >= 0, {unit}"))
        };
        Ok(TransferSettings {
            wind_std_m_s: std(
                &t.wind_std_m_s,
                "stream.transfer.wind_std_m_s",
                d.wind_std_m_s,
                "m/s",
            )?,
            wind_drift_m_s: drift(
                &t.wind_drift_m_s,
                "stream.transfer.wind_drift_m_s",
                d.wind_drift_m_s,
                "m/s",
            )?,
            temperature_std_k: std(
                &t.temperature_std_k,
                "stream.transfer.temperature_std_k",
                d.temperature_std_k,
                "K",
            )?,
            temperature_drift_k: drift(
                &t.temperature_drift_k,
                "stream.transfer.temperature_drift_k",
                d.temperature_drift_k,
                "K",
            )?,
            factor_std: std(&t.factor_std, "stream.transfer.factor_std", d.factor_std, "relative")?,
            aircraft_factor_std: std(
                &t.aircraft_factor_std,
                "stream.transfer.aircraft_factor_std",
                d.aircraft_factor_std,
                "relative",
            )?,
            type_correlation: self.number(
                &t.type_correlation,
                "stream.transfer.type_correlation",
                d.type_correlation,
                |v| (0.0..=1.0).contains(&v),
                "a correlation in [0, 1]",
            )?,
        })
    }
}
