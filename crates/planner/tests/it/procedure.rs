//! Procedure files and route geometry: the PINAR1U fixture, geodesics against Vincenty's
//! formulae written here and a published example, positions along the track, and errors.

use approx::assert_abs_diff_eq;
use geographiclib_rs::{Geodesic, InverseGeodesic};
use ilc_atmosphere::units::{DEG_RAD, FT_M, KT_M_S};
use ilc_planner::PlannerError;
use ilc_planner::procedure::{AltitudeConstraint, Fix, GeoPoint, Procedure, Route};
use proptest::prelude::*;

const PINAR1U: &str = include_str!(concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../fixtures/procedures/LEMD-PINAR1U.toml"
));

const FILE: &str = "LEMD-PINAR1U.toml";

fn pinar1u() -> Procedure {
    Procedure::parse(FILE, PINAR1U).expect("the fixture parses")
}

/// WGS84 semi-major axis, m, and flattening.
const WGS84_A: f64 = 6_378_137.0;
const WGS84_F: f64 = 1.0 / 298.257_223_563;

/// Vincenty's inverse formula (Survey Review 23(176), 1975) on the ellipsoid (a, f): the
/// distance in metres and the forward azimuths at both ends in degrees. An independent
/// implementation to check the route against; not for near-antipodal points.
fn vincenty_inverse(a: f64, f: f64, p1: GeoPoint, p2: GeoPoint) -> (f64, f64, f64) {
    let b = a * (1.0 - f);
    let u1 = ((1.0 - f) * (p1.lat_deg * DEG_RAD).tan()).atan();
    let u2 = ((1.0 - f) * (p2.lat_deg * DEG_RAD).tan()).atan();
    let l = (p2.lon_deg - p1.lon_deg) * DEG_RAD;
    let (sin_u1, cos_u1) = u1.sin_cos();
    let (sin_u2, cos_u2) = u2.sin_cos();
    let mut lambda = l;
    let (mut sin_sigma, mut cos_sigma, mut sigma, mut cos2_alpha, mut cos_2sm) =
        (0.0, 0.0, 0.0, 0.0, 0.0);
    for _ in 0..200 {
        let (sin_l, cos_l) = lambda.sin_cos();
        sin_sigma =
            ((cos_u2 * sin_l).powi(2) + (cos_u1 * sin_u2 - sin_u1 * cos_u2 * cos_l).powi(2)).sqrt();
        cos_sigma = sin_u1 * sin_u2 + cos_u1 * cos_u2 * cos_l;
        sigma = sin_sigma.atan2(cos_sigma);
        let sin_alpha = cos_u1 * cos_u2 * sin_l / sin_sigma;
        cos2_alpha = 1.0 - sin_alpha * sin_alpha;
        cos_2sm =
            if cos2_alpha == 0.0 { 0.0 } else { cos_sigma - 2.0 * sin_u1 * sin_u2 / cos2_alpha };
        let c = f / 16.0 * cos2_alpha * (4.0 + f * (4.0 - 3.0 * cos2_alpha));
        let previous = lambda;
        lambda = l
            + (1.0 - c)
                * f
                * sin_alpha
                * (sigma
                    + c * sin_sigma * (cos_2sm + c * cos_sigma * (-1.0 + 2.0 * cos_2sm * cos_2sm)));
        if (lambda - previous).abs() < 1e-14 {
            break;
        }
    }
    let u_sq = cos2_alpha * (a * a - b * b) / (b * b);
    let big_a = 1.0 + u_sq / 16384.0 * (4096.0 + u_sq * (-768.0 + u_sq * (320.0 - 175.0 * u_sq)));
    let big_b = u_sq / 1024.0 * (256.0 + u_sq * (-128.0 + u_sq * (74.0 - 47.0 * u_sq)));
    let delta_sigma = big_b
        * sin_sigma
        * (cos_2sm
            + big_b / 4.0
                * (cos_sigma * (-1.0 + 2.0 * cos_2sm * cos_2sm)
                    - big_b / 6.0
                        * cos_2sm
                        * (-3.0 + 4.0 * sin_sigma * sin_sigma)
                        * (-3.0 + 4.0 * cos_2sm * cos_2sm)));
    let s = b * big_a * (sigma - delta_sigma);
    let (sin_l, cos_l) = lambda.sin_cos();
    let alpha1 = (cos_u2 * sin_l).atan2(cos_u1 * sin_u2 - sin_u1 * cos_u2 * cos_l);
    let alpha2 = (cos_u1 * sin_l).atan2(-sin_u1 * cos_u2 + cos_u1 * sin_u2 * cos_l);
    (s, (alpha1 / DEG_RAD).rem_euclid(360.0), (alpha2 / DEG_RAD).rem_euclid(360.0))
}

/// Great-circle distance on a sphere of the mean Earth radius R1 = (2a + b) / 3, m.
fn haversine_m(p1: GeoPoint, p2: GeoPoint) -> f64 {
    let r = (2.0 * WGS84_A + WGS84_A * (1.0 - WGS84_F)) / 3.0;
    let (phi1, phi2) = (p1.lat_deg * DEG_RAD, p2.lat_deg * DEG_RAD);
    let d_phi = phi2 - phi1;
    let d_lambda = (p2.lon_deg - p1.lon_deg) * DEG_RAD;
    let h = (d_phi / 2.0).sin().powi(2) + phi1.cos() * phi2.cos() * (d_lambda / 2.0).sin().powi(2);
    2.0 * r * h.sqrt().asin()
}

/// Degrees, minutes, seconds as decimal degrees.
fn dms(d: f64, m: f64, s: f64) -> f64 {
    d + m / 60.0 + s / 3600.0
}

/// The smallest difference of two courses, degrees.
fn course_difference(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(360.0);
    d.min(360.0 - d)
}

/// Geodesic distance between two points on WGS84, m.
fn distance_m(p1: GeoPoint, p2: GeoPoint) -> f64 {
    Geodesic::wgs84().inverse(p1.lat_deg, p1.lon_deg, p2.lat_deg, p2.lon_deg)
}

fn message(error: &PlannerError) -> String {
    error.to_string()
}

/// The line, key and message of a procedure error.
fn parts(error: &PlannerError) -> (Option<usize>, String, String) {
    match error {
        PlannerError::File(e) => (e.line, e.key.clone(), e.message.clone()),
        other => panic!("not a procedure error: {other:?}"),
    }
}

// ---------------------------------------------------------------------------------------------
// The independent reference first: Vincenty's formula against the published example.

#[test]
fn vincenty_here_reproduces_the_flinders_peak_to_buninyong_example() {
    // Geoscience Australia's worked example of Vincenty's (1975) inverse formula on the GRS80
    // ellipsoid (a = 6378137 m, f = 1/298.257222101): s = 54972.271 m, alpha1 = 306 52 05.37,
    // alpha2 (reverse, 2 -> 1) = 127 10 25.07, published to 1 mm and 0.01".
    let flinders = GeoPoint::new(-dms(37.0, 57.0, 3.72030), dms(144.0, 25.0, 29.52440));
    let buninyong = GeoPoint::new(-dms(37.0, 39.0, 10.15610), dms(143.0, 55.0, 35.38390));
    let (a, f) = (6_378_137.0, 1.0 / 298.257_222_101);
    let (s, azi1, azi2) = vincenty_inverse(a, f, flinders, buninyong);
    let arcsec = 1.0 / 3600.0;
    assert_abs_diff_eq!(s, 54_972.271, epsilon = 1e-3);
    assert_abs_diff_eq!(azi1, dms(306.0, 52.0, 5.37), epsilon = 0.006 * arcsec);
    assert_abs_diff_eq!((azi2 + 180.0) % 360.0, dms(127.0, 10.0, 25.07), epsilon = 0.006 * arcsec);
    // The library the route uses agrees on the same ellipsoid.
    let (s_lib, azi1_lib, azi2_lib, _): (f64, f64, f64, f64) = Geodesic::new(a, f).inverse(
        flinders.lat_deg,
        flinders.lon_deg,
        buninyong.lat_deg,
        buninyong.lon_deg,
    );
    assert_abs_diff_eq!(s_lib, 54_972.271, epsilon = 1e-3);
    assert!(course_difference(azi1_lib, azi1) < 1e-8);
    assert!(course_difference(azi2_lib, azi2) < 1e-8);
}

// ---------------------------------------------------------------------------------------------
// PINAR1U

#[test]
fn the_pinar1u_fixture_parses_with_its_published_constraints() {
    let p = pinar1u();
    assert_eq!(
        (p.name.as_str(), p.airport.as_str(), p.runway.as_str()),
        ("PINAR1U", "LEMD", "14L")
    );
    assert_abs_diff_eq!(p.transition_altitude_m.expect("given"), 13_000.0 * FT_M, epsilon = 1e-9);
    assert_eq!(p.departure_end, GeoPoint::new(40.47, -3.53258));
    assert_eq!(p.departure_end_elevation_m, 572.0);
    let names: Vec<&str> = p.fixes.iter().map(|f| f.name.as_str()).collect();
    assert_eq!(names, ["MD050", "MD051", "RBO", "PINAR"]);
    // Paper, Table I.
    let expected = [
        (dms(40.0, 25.0, 54.0220), -dms(3.0, 29.0, 37.3611), 2600.0),
        (dms(40.0, 22.0, 15.4740), -dms(3.0, 19.0, 44.9769), 5700.0),
        (dms(40.0, 51.0, 14.0), -dms(3.0, 14.0, 47.0), 13_000.0),
        (dms(40.0, 58.0, 49.0620), -dms(2.0, 35.0, 56.9980), 13_000.0),
    ];
    for (fix, (lat, lon, min_ft)) in p.fixes.iter().zip(expected) {
        assert_abs_diff_eq!(fix.position.lat_deg, lat, epsilon = 1e-12);
        assert_abs_diff_eq!(fix.position.lon_deg, lon, epsilon = 1e-12);
        assert_eq!(fix.altitude, Some(AltitudeConstraint::AtOrAbove(min_ft * FT_M)));
        assert_eq!(fix.max_speed_cas_m_s, None);
    }
}

#[test]
fn pinar1u_legs_agree_with_vincenty_and_turn_as_published() {
    let p = pinar1u();
    let route = p.route();
    assert_eq!(route.fixes.len(), 4);
    let mut from = p.departure_end;
    let mut along = 0.0;
    for (i, fix) in route.fixes.iter().enumerate() {
        let (s, azi1, azi2) = vincenty_inverse(WGS84_A, WGS84_F, from, fix.position());
        // Vincenty's series is good to well under a millimetre at these distances.
        assert_abs_diff_eq!(fix.leg_m, s, epsilon = 1e-3);
        assert!(course_difference(fix.course_in_deg, azi2) < 1e-7, "{}", fix.name);
        let departure = if i == 0 {
            route.departure_course_deg
        } else {
            route.fixes[i - 1].course_out_deg.expect("not the last fix")
        };
        assert!(course_difference(departure, azi1) < 1e-7, "{}", fix.name);
        // The sphere differs from the ellipsoid by well under 0.5 % at any distance.
        let sphere = haversine_m(from, fix.position());
        assert!((fix.leg_m - sphere).abs() < 5e-3 * fix.leg_m, "{}: {sphere}", fix.name);
        along += fix.leg_m;
        assert_abs_diff_eq!(fix.along_track_m, along, epsilon = 1e-9);
        assert!((0.0..360.0).contains(&fix.course_in_deg));
        from = fix.position();
    }
    assert_eq!(route.total_m(), route.fixes[3].along_track_m);
    // Runway 14L has a true bearing of about 142.2 deg and the first leg is flown on heading
    // 143 M with a variation of about 1 deg W: the DER -> MD050 geodesic lies within a few
    // degrees of both.
    assert!((route.departure_course_deg - 142.2).abs() < 3.0, "{}", route.departure_course_deg);
    // Published: turn left at MD050 and at MD051, right at RBO; nothing after PINAR.
    let turns: Vec<Option<f64>> = route.fixes.iter().map(|f| f.turn_deg).collect();
    assert!(turns[0].is_some_and(|t| t < 0.0), "{turns:?}");
    assert!(turns[1].is_some_and(|t| t < 0.0), "{turns:?}");
    assert!(turns[2].is_some_and(|t| t > 0.0), "{turns:?}");
    assert_eq!(turns[3], None);
    assert_eq!(route.fixes[3].course_out_deg, None);
    for fix in &route.fixes[..3] {
        let out = fix.course_out_deg.expect("not the last fix");
        let turn = fix.turn_deg.expect("not the last fix");
        assert!(course_difference(fix.course_in_deg + turn, out) < 1e-9);
    }
    // The DER -> PINAR distance by the leg lengths is some 130 km: a loose check that nothing
    // is off by a unit.
    assert!((100_000.0..200_000.0).contains(&route.total_m()), "{}", route.total_m());
    let windows = route.altitude_constraints();
    assert_eq!(windows.len(), 4);
    assert_eq!(windows[1].fix, "MD051");
    assert_eq!(windows[1].along_track_m, route.fixes[1].along_track_m);
    assert_abs_diff_eq!(windows[1].min_m.expect("at or above"), 5700.0 * FT_M, epsilon = 1e-9);
    assert_eq!(windows[1].max_m, None);
}

#[test]
fn the_route_course_holds_each_leg_and_steps_at_each_fix_by_its_turn() {
    let route = pinar1u().route();
    let course = route.course().expect("a parsed route");
    let deg = |x: f64| course.at(x) / DEG_RAD;
    let mut start = (route.departure_end, 0.0);
    for (i, fix) in route.fixes.iter().enumerate() {
        // The leg's course is the geodesic's azimuth at its middle, by Vincenty from the
        // midpoint to the fix, over the whole leg: from its start to just before the fix.
        let middle = start.1 + 0.5 * fix.leg_m;
        let (_, azi_middle, _) =
            vincenty_inverse(WGS84_A, WGS84_F, route.position_at(middle).0, fix.position());
        for x in [start.1, middle, fix.along_track_m - 0.01] {
            assert!(course_difference(deg(x), azi_middle) < 1e-6, "{}: {x} m", fix.name);
        }
        // Within the geodesic's change of azimuth over the leg (0.4 deg at most here) of
        // the published departure and arrival courses.
        let departure = if i == 0 {
            route.departure_course_deg
        } else {
            route.fixes[i - 1].course_out_deg.expect("not the last fix")
        };
        assert!(course_difference(deg(middle), departure) < 0.5, "{}", fix.name);
        assert!(course_difference(deg(middle), fix.course_in_deg) < 0.5, "{}", fix.name);
        // At the fix the course steps by the turn there (published: left, left, right), to
        // within the azimuth changes along the two legs.
        if let Some(turn) = fix.turn_deg {
            let step = deg(fix.along_track_m) - deg(fix.along_track_m - 0.01);
            let step = (step + 180.0).rem_euclid(360.0) - 180.0;
            assert!((step - turn).abs() < 0.5, "{}: step {step} deg, turn {turn} deg", fix.name);
        }
        start = (fix.position(), fix.along_track_m);
    }
    let signs: Vec<bool> = route.fixes[..3].iter().map(|f| f.turn_deg > Some(0.0)).collect();
    assert_eq!(signs, [false, false, true]);
    // Past the last fix, the arrival course the route continues on; before the DER, the
    // first leg's.
    let last = route.fixes.last().expect("four fixes");
    assert_eq!(deg(last.along_track_m + 50_000.0), deg(last.along_track_m));
    assert!(course_difference(deg(last.along_track_m), last.course_in_deg) < 1e-9);
    assert_eq!(deg(-500.0), deg(0.0));
}

#[test]
fn positions_along_the_track_lie_on_the_legs() {
    let route = pinar1u().route();
    assert!(distance_m(route.position_at(0.0).0, route.departure_end) < 1e-6);
    let mut start = route.departure_end;
    let mut start_along = 0.0;
    for fix in &route.fixes {
        // At a fix's along-track distance the point is the fix (1 mm), on its arrival course.
        let (at_fix, course) = route.position_at(fix.along_track_m);
        assert!(distance_m(at_fix, fix.position()) < 1e-3, "{}", fix.name);
        assert!(course_difference(course, fix.course_in_deg) < 1e-9);
        // Inside a leg, the distances to both ends add up to the leg: the point is on the
        // geodesic (a point off it by d adds about d^2 / s; 1 mm here means d < ~5 m, and the
        // split itself is checked to 1 mm).
        for fraction in [0.1, 0.37, 0.5, 0.9] {
            let x = start_along + fraction * fix.leg_m;
            let (point, _) = route.position_at(x);
            let (to_start, _, _) = vincenty_inverse(WGS84_A, WGS84_F, start, point);
            let (to_end, _, _) = vincenty_inverse(WGS84_A, WGS84_F, point, fix.position());
            assert_abs_diff_eq!(to_start, fraction * fix.leg_m, epsilon = 1e-3);
            assert_abs_diff_eq!(to_start + to_end, fix.leg_m, epsilon = 1e-3);
        }
        start = fix.position();
        start_along = fix.along_track_m;
    }
}

#[test]
fn past_the_last_fix_the_route_keeps_the_arrival_course() {
    let route = pinar1u().route();
    let last = route.fixes.last().expect("four fixes");
    for beyond_m in [1.0, 10_000.0, 150_000.0] {
        let (point, course) = route.position_at(last.along_track_m + beyond_m);
        // Check with the inverse problem: from PINAR, the point lies beyond_m away on the
        // departure azimuth equal to the arrival course at PINAR.
        let (s, azi1, azi2, _): (f64, f64, f64, f64) =
            Geodesic::wgs84().inverse(last.lat_deg, last.lon_deg, point.lat_deg, point.lon_deg);
        assert_abs_diff_eq!(s, beyond_m, epsilon = 1e-6);
        assert!(course_difference(azi1, last.course_in_deg) < 1e-7, "{beyond_m}: {azi1}");
        assert!(course_difference(azi2, course) < 1e-7, "{beyond_m}: {azi2} vs {course}");
    }
    // Before the DER, the first leg's geodesic extended backwards (the runway behind it).
    let (behind, course) = route.position_at(-1000.0);
    let (s, azi1, _, _): (f64, f64, f64, f64) = Geodesic::wgs84().inverse(
        behind.lat_deg,
        behind.lon_deg,
        route.departure_end.lat_deg,
        route.departure_end.lon_deg,
    );
    assert_abs_diff_eq!(s, 1000.0, epsilon = 1e-6);
    assert!(course_difference(azi1, course) < 1e-7);
    assert!(course_difference(course, route.departure_course_deg) < 0.01);
}

#[test]
fn an_empty_route_stays_at_the_departure_end() {
    let mut p = pinar1u();
    p.fixes.clear();
    let route = p.route();
    assert_eq!(route.total_m(), 0.0);
    assert_eq!(route.position_at(5000.0).0, p.departure_end);
    assert!(route.altitude_constraints().is_empty());
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// Random mid-latitude legs of up to ~300 km: the route's legs and courses match Vincenty,
    /// and every fix is found again at its along-track distance.
    #[test]
    fn random_routes_match_vincenty(
        start in (-60.0..60.0f64, -179.0..179.0f64),
        steps in prop::collection::vec((-2.0..2.0f64, -2.0..2.0f64), 1..6),
    ) {
        let mut fixes = Vec::new();
        let mut at = GeoPoint::new(start.0, start.1);
        for (i, (d_lat, d_lon)) in steps.iter().enumerate() {
            let lon = (at.lon_deg + d_lon + 180.0).rem_euclid(360.0) - 180.0;
            at = GeoPoint::new(at.lat_deg + d_lat, lon);
            let name = format!("F{i}");
            fixes.push(Fix { name, position: at, altitude: None, max_speed_cas_m_s: None });
        }
        let procedure = Procedure {
            name: "RANDOM".into(),
            airport: "XXXX".into(),
            runway: "01".into(),
            transition_altitude_m: None,
            departure_end: GeoPoint::new(start.0, start.1),
            departure_end_elevation_m: 0.0,
            fixes,
        };
        let route: Route = procedure.route();
        let mut from = procedure.departure_end;
        for fix in &route.fixes {
            let (s, _, azi2) = vincenty_inverse(WGS84_A, WGS84_F, from, fix.position());
            prop_assert!((fix.leg_m - s).abs() < 1e-3, "{} vs {s}", fix.leg_m);
            if s > 1.0 {
                prop_assert!(course_difference(fix.course_in_deg, azi2) < 1e-6);
                let (point, _) = route.position_at(fix.along_track_m);
                prop_assert!(distance_m(point, fix.position()) < 1e-3);
            }
            from = fix.position();
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Writing

#[test]
fn the_written_procedure_reads_back_exactly() {
    let p = pinar1u();
    let written = p.to_toml();
    assert_eq!(Procedure::parse("written.toml", &written), Ok(p.clone()));
    let mut varied = p;
    varied.name = "A \"quoted\" name\\".into();
    varied.transition_altitude_m = None;
    varied.fixes[0].altitude = Some(AltitudeConstraint::Between(3048.0, 13_000.0 * FT_M));
    varied.fixes[1].altitude = Some(AltitudeConstraint::At(1234.5678));
    varied.fixes[2].altitude = Some(AltitudeConstraint::AtOrBelow(0.1 + 0.2));
    varied.fixes[3].altitude = None;
    varied.fixes[3].max_speed_cas_m_s = Some(250.0 * KT_M_S);
    assert_eq!(Procedure::parse("written.toml", &varied.to_toml()), Ok(varied));
}

// ---------------------------------------------------------------------------------------------
// Errors: each names the file, the line and the key, and says what was expected.

/// The fixture with `from` replaced by `to` (which must occur).
fn edited(from: &str, to: &str) -> String {
    assert!(PINAR1U.contains(from), "{from}");
    PINAR1U.replacen(from, to, 1)
}

/// The 1-based line of the first occurrence of `needle` in `text`.
fn line_of(text: &str, needle: &str) -> usize {
    let at = text.find(needle).expect("present");
    text[..at].matches('\n').count() + 1
}

fn parse_error(text: &str) -> PlannerError {
    Procedure::parse(FILE, text).expect_err("rejected")
}

#[test]
fn an_unknown_key_is_rejected_with_the_valid_keys() {
    let text = edited("lat = \"40 22 15.4740 N\"", "latitude = \"40 22 15.4740 N\"");
    let error = parse_error(&text);
    let (line, key, msg) = parts(&error);
    assert_eq!(line, Some(line_of(&text, "latitude")));
    assert_eq!(key, "fixes[1].latitude");
    assert!(
        msg.contains(
            "unknown field `latitude`, expected one of `name`, `lat`, `lon`, `altitude`, `speed`"
        ),
        "{msg}"
    );
    assert!(
        message(&error)
            .starts_with(&format!("{FILE}:{}: fixes[1].latitude: ", line_of(&text, "latitude")))
    );
    let text = edited("runway = \"14L\"", "runway = \"14L\"\nrunways = 2");
    let (line, key, msg) = parts(&parse_error(&text));
    assert_eq!((line, key.as_str()), (Some(line_of(&text, "runways")), "runways"));
    assert!(msg.contains("expected one of `name`, `airport`, `runway`"), "{msg}");
    let text = edited("elevation = \"572 m\"", "elevation = \"572 m\"\nheight = \"1 m\"");
    let (line, key, _) = parts(&parse_error(&text));
    assert_eq!((line, key.as_str()), (Some(line_of(&text, "height")), "departure_end.height"));
    let text = edited("[[fixes]]", "[[fix]]");
    let (line, key, msg) = parts(&parse_error(&text));
    assert_eq!((line, key.as_str()), (Some(line_of(&text, "[[fix]]")), "fix"));
    assert!(msg.contains("unknown field `fix`"), "{msg}");
}

#[test]
fn a_syntax_error_names_the_line() {
    let text = edited("name = \"MD051\"", "name = \"MD051");
    let error = parse_error(&text);
    let (line, key, _) = parts(&error);
    assert_eq!(line, Some(line_of(&text, "name = \"MD051")));
    assert_eq!(key, "TOML syntax");
    assert!(message(&error).starts_with(&format!("{FILE}:{}: TOML syntax: ", line.unwrap_or(0))));
    let text = edited("[[fixes]]\nname = \"RBO\"", "[[fixes]\nname = \"RBO\"");
    let (line, _, msg) = parts(&parse_error(&text));
    assert_eq!(line, Some(line_of(&text, "[[fixes]\n")), "{msg}");
}

#[test]
fn a_type_error_names_the_key_and_line() {
    let text =
        edited("altitude = { at_or_above = \"5700 ft\" }", "altitude = { at_or_above = 5700 }");
    let (line, key, msg) = parts(&parse_error(&text));
    assert_eq!(
        (line, key.as_str()),
        (Some(line_of(&text, "at_or_above = 5700")), "fixes[1].altitude.at_or_above")
    );
    assert!(
        msg.contains("invalid type: integer `5700`, expected an altitude with its unit"),
        "{msg}"
    );
    let text = edited("lon = \"003 14 47 W\"", "lon = true");
    let (line, key, msg) = parts(&parse_error(&text));
    assert_eq!((line, key.as_str()), (Some(line_of(&text, "lon = true")), "fixes[2].lon"));
    assert!(msg.contains("expected decimal degrees (a number) or a string"), "{msg}");
    let text = edited("name = \"PINAR1U\"", "name = 1");
    let (_, key, msg) = parts(&parse_error(&text));
    assert_eq!(key, "name");
    assert!(msg.contains("expected a string"), "{msg}");
}

#[test]
fn bad_coordinates_name_the_key_and_what_was_expected() {
    let cases = [
        ("\"40 22 15.4740 N\"", "\"40 62 15.4740 N\"", "fixes[1].lat", "minutes must be below 60"),
        ("\"40 22 15.4740 N\"", "\"40 22 65.4740 N\"", "fixes[1].lat", "seconds must be below 60"),
        ("\"40 22 15.4740 N\"", "\"40 22 15.4740 W\"", "fixes[1].lat", "hemisphere is N or S"),
        ("\"40 22 15.4740 N\"", "\"40 22 N\"", "fixes[1].lat", "found 3 parts"),
        ("\"40 22 15.4740 N\"", "\"94 22 15.4740 N\"", "fixes[1].lat", "at most 90 degrees"),
        ("\"003 19 44.9769 W\"", "\"183 19 44.9769 W\"", "fixes[1].lon", "at most 180 degrees"),
        ("\"003 19 44.9769 W\"", "\"003 19 44.9769 S\"", "fixes[1].lon", "hemisphere is E or W"),
        ("lon = -3.53258", "lon = -183.5", "departure_end.lon", "lies in [-180, 180]"),
    ];
    for (from, to, want_key, want) in cases {
        let text = edited(from, to);
        let (line, key, msg) = parts(&parse_error(&text));
        assert_eq!(line, Some(line_of(&text, to)), "{to}");
        assert_eq!(key, want_key, "{to}");
        assert!(msg.contains(want), "{to}: {msg}");
    }
}

#[test]
fn bad_altitudes_and_speeds_name_the_key() {
    let text = edited("\"2600 ft\"", "\"2600 feet\"");
    let (line, key, msg) = parts(&parse_error(&text));
    assert_eq!(
        (line, key.as_str()),
        (Some(line_of(&text, "2600 feet")), "fixes[0].altitude.at_or_above")
    );
    assert!(msg.contains("expected an altitude with its unit, like \"2600 ft\""), "{msg}");
    let text = edited("elevation = \"572 m\"", "elevation = \"572\"");
    assert_eq!(parts(&parse_error(&text)).1, "departure_end.elevation");
    let text = edited(
        "altitude = { at_or_above = \"13000 ft\" }\n\n[[fixes]]\nname = \"PINAR\"",
        "speed = { at_or_below = \"250 knots\" }\n\n[[fixes]]\nname = \"PINAR\"",
    );
    let (line, key, msg) = parts(&parse_error(&text));
    assert_eq!(
        (line, key.as_str()),
        (Some(line_of(&text, "250 knots")), "fixes[2].speed.at_or_below")
    );
    assert!(msg.contains("like \"250 kt\""), "{msg}");
    let text = edited(
        "altitude = { at_or_above = \"2600 ft\" }",
        "altitude = { at_or_above = \"2600 ft\" }\nspeed = { at_or_below = \"250 kt\" }",
    );
    let p = Procedure::parse(FILE, &text).expect("a speed limit parses");
    assert_abs_diff_eq!(
        p.fixes[0].max_speed_cas_m_s.expect("given"),
        250.0 * KT_M_S,
        epsilon = 1e-12
    );
    assert_eq!(p.route().fixes[0].max_speed_cas_m_s, p.fixes[0].max_speed_cas_m_s);
}

#[test]
fn constraint_kinds_are_checked() {
    let unknown = edited("at_or_above = \"5700 ft\"", "above = \"5700 ft\"");
    let (line, key, msg) = parts(&parse_error(&unknown));
    assert_eq!(
        (line, key.as_str()),
        (Some(line_of(&unknown, "above = \"5700")), "fixes[1].altitude.above")
    );
    assert!(
        msg.contains(
            "unknown field `above`, expected one of `at_or_above`, `at_or_below`, `at`, `between`"
        ),
        "{msg}"
    );
    let two = edited("at_or_above = \"5700 ft\"", "at_or_above = \"5700 ft\", at = \"FL100\"");
    let (_, key, msg) = parts(&parse_error(&two));
    assert_eq!(key, "fixes[1].altitude");
    let want =
        "expected exactly one of at_or_above, at_or_below, at, between; found at_or_above and at";
    assert!(msg.contains(want), "{msg}");
    let none = edited("{ at_or_above = \"5700 ft\" }", "{}");
    assert!(parts(&parse_error(&none)).2.contains("found none"));
    let reversed = edited("{ at_or_above = \"5700 ft\" }", "{ between = [\"FL130\", \"FL100\"] }");
    let (line, key, msg) = parts(&parse_error(&reversed));
    assert_eq!(
        (line, key.as_str()),
        (Some(line_of(&reversed, "FL130\", \"FL100")), "fixes[1].altitude.between")
    );
    assert!(
        msg.contains(
            "the lower limit \"FL130\" (3962.4 m) is above the upper limit \"FL100\" (3048 m)"
        ),
        "{msg}"
    );
    let three =
        edited("{ at_or_above = \"5700 ft\" }", "{ between = [\"FL100\", \"FL110\", \"FL130\"] }");
    assert!(parts(&parse_error(&three)).2.contains("expected two altitudes [lower, upper]"));
    let bad_item = edited("{ at_or_above = \"5700 ft\" }", "{ between = [\"FL100\", \"high\"] }");
    assert_eq!(parts(&parse_error(&bad_item)).1, "fixes[1].altitude.between[1]");
    let good = edited("{ at_or_above = \"5700 ft\" }", "{ between = [\"FL100\", \"13000 ft\"] }");
    let p = Procedure::parse(FILE, &good).expect("a window parses");
    let window = p.fixes[1].altitude.expect("given");
    assert_eq!(window, AltitudeConstraint::Between(3048.0, 13_000.0 * FT_M));
    assert_eq!((window.min_m(), window.max_m()), (Some(3048.0), Some(13_000.0 * FT_M)));
    let below = edited("{ at_or_above = \"5700 ft\" }", "{ at_or_below = \"FL100\" }");
    let route = Procedure::parse(FILE, &below).expect("parses").route();
    assert_eq!((route.fixes[1].min_alt_m, route.fixes[1].max_alt_m), (None, Some(3048.0)));
    let at = edited("{ at_or_above = \"5700 ft\" }", "{ at = \"1500 m\" }");
    let route = Procedure::parse(FILE, &at).expect("parses").route();
    assert_eq!((route.fixes[1].min_alt_m, route.fixes[1].max_alt_m), (Some(1500.0), Some(1500.0)));
}

#[test]
fn missing_keys_and_inconsistent_fixes_are_reported() {
    let text = edited("name = \"MD051\"\n", "");
    let (line, key, msg) = parts(&parse_error(&text));
    assert_eq!(key, "fixes[1].name");
    assert_eq!(line, Some(line_of(&text, "lat = \"40 22 15.4740 N\"") - 1), "the [[fixes]] header");
    assert!(msg.contains("missing; expected the fix's name"), "{msg}");
    let text = edited("runway = \"14L\"\n", "");
    let (line, key, _) = parts(&parse_error(&text));
    assert_eq!((line, key.as_str()), (None, "runway"));
    let text = edited("elevation = \"572 m\"", "");
    assert_eq!(parts(&parse_error(&text)).1, "departure_end.elevation");
    let text = edited("[departure_end]\nlat = 40.47000\n", "[departure_end]\n");
    assert_eq!(parts(&parse_error(&text)).1, "departure_end.lat");
    let no_fixes = PINAR1U.split("[[fixes]]").next().expect("the header part");
    let (_, key, msg) = parts(&parse_error(no_fixes));
    assert_eq!(key, "fixes");
    assert!(msg.contains("one [[fixes]] table per fix"), "{msg}");
    let text = edited("name = \"RBO\"", "name = \"MD050\"");
    let (line, key, msg) = parts(&parse_error(&text));
    assert_eq!(
        (line, key.as_str()),
        (Some(line_of(&text, "name = \"MD050\"   #")), "fixes[2].name")
    );
    assert!(msg.contains("\"MD050\" is also the name of fixes[0]"), "{msg}");
    let text = edited(
        "\"40 22 15.4740 N\"\nlon = \"003 19 44.9769 W\"",
        "\"40 25 54.0220 N\"\nlon = \"003 29 37.3611 W\"",
    );
    let (_, key, msg) = parts(&parse_error(&text));
    assert_eq!(key, "fixes[1]");
    assert!(msg.contains("MD051 lies 0.000 m from MD050"), "{msg}");
}

#[test]
fn blank_names_are_rejected() {
    let text = edited("name = \"PINAR\"", "name = \"  \"");
    let (_, key, msg) = parts(&parse_error(&text));
    assert_eq!(key, "fixes[3].name");
    assert!(msg.contains("found an empty string"), "{msg}");
}

// ---------------------------------------------------------------------------------------------
// Robustness: parse never panics, and whatever it accepts writes back and routes.

/// Parse `text`; when it parses, the procedure writes back exactly and its route is finite.
fn exercise(text: &str) -> Result<(), TestCaseError> {
    if let Ok(p) = Procedure::parse("fuzz.toml", text) {
        prop_assert_eq!(Procedure::parse("fuzz.toml", &p.to_toml()), Ok(p.clone()));
        let route = p.route();
        prop_assert!(route.fixes.iter().all(|f| f.leg_m >= 1.0 && f.along_track_m.is_finite()));
        let (point, course) = route.position_at(route.total_m() * 0.5);
        prop_assert!(point.lat_deg.is_finite() && point.lon_deg.is_finite() && course.is_finite());
    }
    Ok(())
}

/// Pieces that make mutations of a procedure file interesting.
fn fragment() -> impl Strategy<Value = String> {
    prop_oneof![
        Just(String::new()),
        Just("\n".to_owned()),
        Just("[[fixes]]\n".to_owned()),
        Just("\"".to_owned()),
        Just("=".to_owned()),
        Just(" N".to_owned()),
        Just(" W".to_owned()),
        Just("60".to_owned()),
        Just("FL".to_owned()),
        Just(" ft".to_owned()),
        Just("between = [\"FL100\", \"FL090\"]".to_owned()),
        "[ -~]{0,8}",
        any::<String>(),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn parse_never_panics_on_arbitrary_text(text in any::<String>()) {
        exercise(&text)?;
    }

    #[test]
    fn parse_never_panics_on_a_mutated_fixture(
        start in any::<prop::sample::Index>(),
        length in 0usize..12,
        insert in fragment(),
    ) {
        // Replace a run of up to 12 characters of the fixture by a fragment.
        let chars: Vec<char> = PINAR1U.chars().collect();
        let from = start.index(chars.len() + 1);
        let to = (from + length).min(chars.len());
        let mut text: String = chars[..from].iter().collect();
        text.push_str(&insert);
        text.extend(&chars[to..]);
        exercise(&text)?;
    }

    #[test]
    fn a_changed_digit_is_read_or_reported(
        which in any::<prop::sample::Index>(),
        digit in 0u8..10,
    ) {
        // Change one digit of the fixture: the parse succeeds or names a line of the file.
        let digits: Vec<usize> =
            PINAR1U.char_indices().filter(|(_, c)| c.is_ascii_digit()).map(|(i, _)| i).collect();
        let at = digits[which.index(digits.len())];
        let mut text = PINAR1U.to_owned();
        text.replace_range(at..at + 1, &char::from(b'0' + digit).to_string());
        exercise(&text)?;
        if let Err(error) = Procedure::parse(FILE, &text) {
            // A value error points at the changed line; a duplicate name (`MD050` turned into
            // `MD051`) at the second of the two, which may be another line.
            let (line, key, message) = parts(&error);
            let changed = text[..at].matches('\n').count() + 1;
            if message.contains("is also the name of") {
                prop_assert!(line.is_some_and(|l| l >= changed), "{}", error);
            } else {
                prop_assert_eq!(line, Some(changed), "{}", error);
            }
            prop_assert!(!key.is_empty());
        }
    }
}
