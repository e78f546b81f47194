//! Integration tests of ilc-dynamics: the equations against hand-written Eqs. (21)/(23), the
//! Jacobians against central differences, the integrator against its order.

use approx::assert_relative_eq;
use ilc_atmosphere::isa;
use ilc_atmosphere::temperature::AlongTrackTemperature;
use ilc_atmosphere::wind::{ProfileRow, WindModel, WindProfile};
use ilc_bada::Configuration;
use ilc_dynamics::linearize::{self, LinearizeError};
use ilc_dynamics::reference::{ExampleClimb, SteadyClimb, example_climb};
use ilc_dynamics::{
    Course, Discretization, Dynamics, ModelParameters, OutputSelection, RouteLeg, ThreeDofModel,
    VerticalModel, rollout, step, three_dof, vertical,
};

const G0: f64 = 9.80665;

fn model(params: ModelParameters) -> VerticalModel {
    VerticalModel::new(ilc_bada::bundled::open_a320().expect("bundled A320"), params)
}

/// A small deterministic generator for test points (xorshift64*).
struct Points(u64);

impl Points {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }

    fn within(&mut self, low: f64, high: f64) -> f64 {
        low + (high - low) * self.next()
    }

    /// A state and input of the vertical model inside its normal domain.
    fn vertical(&mut self) -> ([f64; 5], [f64; 2]) {
        let x = [
            self.within(120.0, 240.0),
            self.within(-0.05, 0.12),
            self.within(0.0, 2e5),
            self.within(500.0, 11_000.0),
            self.within(50_000.0, 76_000.0),
        ];
        (x, [self.within(30e3, 150e3), self.within(0.2, 0.9)])
    }
}

fn sheared_wind() -> WindModel {
    let rows = [
        ProfileRow { alt_m: 0.0, speed_m_s: 5.0, from_direction_rad: 250f64.to_radians() },
        ProfileRow { alt_m: 12_000.0, speed_m_s: 45.0, from_direction_rad: 290f64.to_radians() },
    ];
    WindModel::Profile(WindProfile::new(&rows).expect("valid profile"))
}

#[test]
fn calm_wind_is_exactly_equation_23() {
    let m = model(ModelParameters::nominal());
    let ac = &m.aircraft;
    let mut points = Points(7);
    for _ in 0..50 {
        let (x, u) = points.vertical();
        let [v, gamma, _, h, mass] = x;
        let [thrust, cl] = u;
        // Eq. (23) written out: L = C_L q S, D = (C_D0 + K C_L^2) q S, m' = -eta(V) T.
        let q_s = 0.5 * isa::density(h, 0.0) * v * v * 122.6;
        let drag = (0.018 + 0.039 * cl * cl) * q_s;
        let expected = [
            (thrust - drag - mass * G0 * gamma.sin()) / mass,
            (cl * q_s - mass * G0 * gamma.cos()) / (mass * v),
            v * gamma.cos(),
            v * gamma.sin(),
            -thrust * ac.thrust_specific_fuel_consumption(v),
        ];
        let got = m.derivative(&x, &u, 0.0);
        for i in 0..5 {
            assert_relative_eq!(got[i], expected[i], max_relative = 1e-12, epsilon = 1e-15);
        }
    }
}

#[test]
fn parameters_scale_the_forces_they_name() {
    let nominal = model(ModelParameters::nominal());
    let perturbed = model(ModelParameters {
        drag_factor: 1.1,
        thrust_factor: 0.95,
        fuel_flow_factor: 1.03,
        isa_dev_k: 12.0,
        ..ModelParameters::nominal()
    });
    let (x, u) = ([180.0, 0.04, 0.0, 5000.0, 64_000.0], [90e3, 0.5]);
    let ac = &nominal.aircraft;
    let rho = isa::density(5000.0, 12.0);
    let q_s = 0.5 * rho * 180.0 * 180.0 * 122.6;
    let drag = 1.1 * ac.drag_coefficient(0.5, Configuration::Cruise, false) * q_s;
    let got = perturbed.derivative(&x, &u, 0.0);
    assert_relative_eq!(
        got[vertical::V],
        (0.95 * 90e3 - drag) / 64_000.0 - G0 * 0.04f64.sin(),
        max_relative = 1e-12
    );
    assert_relative_eq!(
        got[vertical::M],
        -1.03 * ac.fuel_flow_nominal(0.95 * 90e3, 180.0),
        max_relative = 1e-12
    );
    assert!(
        got[vertical::GAMMA] < nominal.derivative(&x, &u, 0.0)[vertical::GAMMA],
        "less lift when warm"
    );
    assert_eq!(
        ModelParameters { mass_offset_kg: -800.0, ..ModelParameters::nominal() }
            .initial_mass_kg(65_000.0),
        64_200.0
    );
}

/// A wind of `speed_m_s` from `from_deg` at every altitude.
fn uniform_wind(speed_m_s: f64, from_deg: f64) -> WindModel {
    let row = ProfileRow { alt_m: 0.0, speed_m_s, from_direction_rad: from_deg.to_radians() };
    WindModel::Profile(WindProfile::new(&[row]).expect("valid"))
}

fn on_course(wind: WindModel, course: Course) -> ModelParameters {
    ModelParameters { wind, course, ..ModelParameters::nominal() }
}

/// Legs of a route like PINAR1U's (courses 142, 110, 8 and 58 degrees), starting at 0 m,
/// 5.4 km, 20 km and 75 km.
fn route() -> Course {
    let legs = [(0.0, 142.0), (5_400.0, 110.0), (20_000.0, 8.0), (75_000.0, 58.0)]
        .map(|(start_m, deg): (f64, f64)| RouteLeg { start_m, course_rad: deg.to_radians() });
    Course::route(&legs).expect("valid legs")
}

#[test]
fn wind_enters_the_kinematics_and_through_its_gradient_the_dynamics() {
    let (x, u) = ([180.0, 0.06, 0.0, 4000.0, 64_000.0], [100e3, 0.5]);
    let calm = model(ModelParameters::nominal()).derivative(&x, &u, 0.0);
    // A uniform tailwind of 20 m/s on an eastbound track (wind from the west): only x' moves.
    let east = Course::Fixed(std::f64::consts::FRAC_PI_2);
    let tail = model(on_course(uniform_wind(20.0, 270.0), east)).derivative(&x, &u, 0.0);
    assert_relative_eq!(tail[vertical::X], calm[vertical::X] + 20.0, max_relative = 1e-12);
    for i in [vertical::V, vertical::GAMMA, vertical::H, vertical::M] {
        assert_eq!(tail[i], calm[i]);
    }
    // A sheared wind with a crosswind: V' and gamma' change by -W' cos(gamma) and
    // W' sin(gamma) / V, with W' the gradient along the crab heading times V sin(gamma);
    // the gradients by central differences of the profile resolved on the course.
    // On a course of 30 degrees the wind from about 265 degrees is mostly across.
    let course_rad = 30f64.to_radians();
    let sheared = on_course(sheared_wind(), Course::Fixed(course_rad));
    let resolved = |h: f64| {
        use ilc_atmosphere::wind::{WindField, WindQuery};
        let w = sheared.wind.wind(&WindQuery::at_altitude(h, course_rad));
        (w.along_m_s, w.cross_m_s)
    };
    let ((along, cross), (up, down)) = (resolved(4000.0), (resolved(4001.0), resolved(3999.0)));
    assert!(cross.abs() > 15.0, "the test wants a crosswind, found {cross} m/s");
    let (d_along, d_cross) = ((up.0 - down.0) / 2.0, (up.1 - down.1) / 2.0);
    let horizontal = 180.0 * 0.06f64.cos();
    let sin_delta = -cross / horizontal;
    let cos_delta = (1.0 - sin_delta * sin_delta).sqrt();
    let w_dot = (d_along * cos_delta + d_cross * sin_delta) * 180.0 * 0.06f64.sin();
    let got = model(sheared).derivative(&x, &u, 0.0);
    assert_relative_eq!(
        got[vertical::V],
        calm[vertical::V] - w_dot * 0.06f64.cos(),
        max_relative = 1e-9
    );
    assert_relative_eq!(
        got[vertical::GAMMA],
        calm[vertical::GAMMA] + w_dot * 0.06f64.sin() / 180.0,
        max_relative = 1e-9
    );
    assert_relative_eq!(got[vertical::X], horizontal * cos_delta + along, max_relative = 1e-12);
}

#[test]
fn the_ground_speed_closes_the_vector_triangle() {
    // Air vector + wind vector = ground vector along the track. 3-4-5: an air vector of
    // 250 m/s (level) against a crosswind of 150 m/s (from the north, on an eastbound
    // track) leaves 200 m/s along the track.
    let east = Course::Fixed(std::f64::consts::FRAC_PI_2);
    let level = [250.0, 0.0, 0.0, 3000.0, 64_000.0];
    let u = [100e3, 0.5];
    let crossed = model(on_course(uniform_wind(150.0, 0.0), east)).derivative(&level, &u, 0.0);
    assert_relative_eq!(crossed[vertical::X], 200.0, max_relative = 1e-14);
    // Any wind, course and climb: with the track's unit vector e and the wind vector w
    // (north, east), the ground speed g solves |g e - w| = V cos(gamma), the larger root of
    // g^2 - 2 (e.w) g + |w|^2 - (V cos gamma)^2 = 0.
    let mut points = Points(19);
    for _ in 0..40 {
        let (speed_m_s, from_deg, course_deg) =
            (points.within(0.0, 60.0), points.within(0.0, 360.0), points.within(0.0, 360.0));
        let (x, u) = points.vertical();
        let from = from_deg.to_radians();
        let w = [-speed_m_s * from.cos(), -speed_m_s * from.sin()];
        let e = [course_deg.to_radians().cos(), course_deg.to_radians().sin()];
        let e_w = e[0] * w[0] + e[1] * w[1];
        let air = x[vertical::V] * x[vertical::GAMMA].cos();
        let ground = e_w + (e_w * e_w - speed_m_s * speed_m_s + air * air).sqrt();
        let course = Course::Fixed(course_deg.to_radians());
        let got =
            model(on_course(uniform_wind(speed_m_s, from_deg), course)).derivative(&x, &u, 0.0);
        assert_relative_eq!(got[vertical::X], ground, max_relative = 1e-12);
    }
    // A crosswind at or beyond the horizontal airspeed leaves no heading that holds the
    // track: the model's domain ends (NaN), and so does its linearisation.
    let slow: [f64; 5] = [120.0, 0.0, 0.0, 3000.0, 64_000.0];
    let beyond =
        model(on_course(uniform_wind(130.0, 0.0), Course::Fixed(std::f64::consts::FRAC_PI_2)));
    assert!(beyond.derivative(&slow, &u, 0.0)[vertical::X].is_nan());
    let disc = Discretization::new(1.0);
    assert_eq!(
        linearize::linearize_along(&beyond, &disc, &[slow, slow], &[u]),
        Err(LinearizeError::NotFinite { sample: 0 })
    );
}

#[test]
fn the_3dof_model_crabbed_on_the_track_is_the_vertical_model() {
    let mut points = Points(11);
    for (wind, course) in [
        (WindModel::default(), Course::default()),
        (WindModel::default(), route()),
        (sheared_wind(), Course::default()),
        (sheared_wind(), route()),
    ] {
        let params = on_course(wind, course.clone());
        let vertical_model = model(params.clone());
        let full = ThreeDofModel::new(vertical_model.aircraft.clone(), params.clone());
        for _ in 0..20 {
            let (x, u) = points.vertical();
            let c = course.at(x[vertical::X]);
            // The wind north and east by hand from the profile (the 3-DOF model reads it
            // on a northbound course), resolved across the track; the heading that holds
            // the track, c + delta, has V cos(gamma) sin(delta) = -W_c.
            let north_east = {
                use ilc_atmosphere::wind::{WindField, WindQuery};
                let w = params.wind.wind(&WindQuery::at_altitude(x[vertical::H], 0.0));
                (w.along_m_s, w.cross_m_s)
            };
            let cross = north_east.1 * c.cos() - north_east.0 * c.sin();
            let horizontal = x[vertical::V] * x[vertical::GAMMA].cos();
            let heading = c + (-cross / horizontal).asin();
            // Wings level at that heading: the vertical plane of Eq. (21).
            let x3 = [x[0], heading, x[1], x[2], 0.0, x[3], x[4]];
            let u3 = [u[0], 0.0, u[1]];
            let d2 = vertical_model.derivative(&x, &u, 0.0);
            let d3 = full.derivative(&x3, &u3, 0.0);
            // The 3-DOF ground velocity along and across the track.
            let along = d3[three_dof::XE] * c.cos() + d3[three_dof::YE] * c.sin();
            let across = d3[three_dof::YE] * c.cos() - d3[three_dof::XE] * c.sin();
            for (got, want) in [
                (d3[three_dof::V], d2[vertical::V]),
                (d3[three_dof::GAMMA], d2[vertical::GAMMA]),
                (along, d2[vertical::X]),
                (d3[three_dof::HE], d2[vertical::H]),
                (d3[three_dof::M], d2[vertical::M]),
            ] {
                // Both sum terms up to V = 240 m/s along different routes (the heading's
                // sine and cosine against the crab's square root): 1e-12 relative, and
                // 1e-12 of 240 m/s absolute for rates that nearly cancel.
                assert_relative_eq!(got, want, max_relative = 1e-12, epsilon = 3e-10);
            }
            assert!(across.abs() < 1e-10, "cross-track ground speed {across} m/s");
        }
    }
    // Banked flight turns: chi' = L sin(mu) / (m V cos(gamma)) in calm air.
    let full = ThreeDofModel::new(
        ilc_bada::bundled::open_a320().expect("bundled"),
        ModelParameters::nominal(),
    );
    let x3 = [180.0, 0.3, 0.02, 0.0, 0.0, 3000.0, 64_000.0];
    let u3 = [80e3, 25f64.to_radians(), 0.6];
    let lift = 0.6 * 0.5 * isa::density(3000.0, 0.0) * 180.0 * 180.0 * 122.6;
    let d3 = full.derivative(&x3, &u3, 0.0);
    assert_relative_eq!(
        d3[three_dof::CHI],
        lift * 25f64.to_radians().sin() / (64_000.0 * 180.0 * 0.02f64.cos()),
        max_relative = 1e-12
    );
    assert_relative_eq!(
        d3[three_dof::YE],
        180.0 * 0.02f64.cos() * 0.3f64.sin(),
        max_relative = 1e-12
    );
}

#[test]
fn on_a_route_the_wind_is_resolved_on_the_leg_and_steps_at_the_fix() {
    let route = route();
    let (u, t) = ([100e3, 0.5], 0.0);
    let on = |course: Course| model(on_course(sheared_wind(), course));
    let on_route = on(route.clone());
    // On each leg the route model is the single-course model of that leg, bit for bit, and
    // so are its exact Jacobians; at a fix (x = the next leg's start) it is the next leg's:
    // the one-sided Jacobian from beyond the fix.
    for (x_m, leg_course_deg) in
        [(-50.0, 142.0), (5_399.0, 142.0), (5_400.0, 110.0), (30_000.0, 8.0), (75_000.0, 58.0)]
    {
        let x = [200.0, 0.05, x_m, 3500.0, 63_000.0];
        let single = on(Course::Fixed(f64::to_radians(leg_course_deg)));
        assert_eq!(on_route.derivative(&x, &u, t), single.derivative(&x, &u, t), "x = {x_m}");
        assert_eq!(
            linearize::continuous_jacobians(&on_route, &x, &u, t),
            linearize::continuous_jacobians(&single, &x, &u, t),
            "x = {x_m}"
        );
    }
    // The 32 degree turn at 5.4 km steps the ground speed, not the airspeed's rate by much.
    let before = on_route.derivative(&[200.0, 0.05, 5_399.9, 3500.0, 63_000.0], &u, t);
    let after = on_route.derivative(&[200.0, 0.05, 5_400.0, 3500.0, 63_000.0], &u, t);
    assert!((after[vertical::X] - before[vertical::X]).abs() > 1.0);
}

/// Central differences of `g` in each of the `n` coordinates with steps `h`.
fn central<const N: usize, const M: usize>(
    x: &[f64; N],
    h: &[f64; N],
    g: impl Fn(&[f64; N]) -> [f64; M],
) -> [[f64; N]; M] {
    let mut jac = [[0.0; N]; M];
    for j in 0..N {
        let (mut up, mut down) = (*x, *x);
        up[j] += h[j];
        down[j] -= h[j];
        let (gu, gd) = (g(&up), g(&down));
        for i in 0..M {
            jac[i][j] = (gu[i] - gd[i]) / (2.0 * h[j]);
        }
    }
    jac
}

/// Entry-wise comparison against a central difference of steps `h` at a point where the
/// function has values `f`. The difference's truncation error is ~(h/L)^2 of an entry, with
/// h/L ~ 1e-4 or less here, covered by 1e-6 relative; its rounding error is about
/// eps |f_i| / h_j, covered by 16 eps |f_i| / h_j.
fn assert_jacobian_close<const N: usize, const M: usize>(
    ad: &[[f64; N]; M],
    fd: &[[f64; N]; M],
    f: &[f64; M],
    h: &[f64; N],
    what: &str,
) {
    for i in 0..M {
        for j in 0..N {
            let tolerance =
                1e-6 * ad[i][j].abs() + 16.0 * f64::EPSILON * f[i].abs().max(1.0) / h[j];
            assert!(
                (ad[i][j] - fd[i][j]).abs() <= tolerance,
                "{what}[{i}][{j}]: AD {} vs FD {} (tolerance {tolerance:e})",
                ad[i][j],
                fd[i][j]
            );
        }
    }
}

#[test]
fn step_map_jacobians_match_central_differences() {
    let mut points = Points(3);
    let disc = Discretization { dt_s: 1.0, substeps: 2 };
    let hx = [1e-2, 1e-5, 1.0, 0.1, 1.0];
    let hu = [10.0, 1e-4];
    let mut checked = 0;
    // A temperature field along the route, -8 K + 3e-4 K/m of altitude - 2e-6 K/m along the
    // track: one cell wider than every point, so that it is smooth where differenced.
    let field = AlongTrackTemperature::new(
        vec![-1e6, 1e6],
        vec![-1000.0, 20_000.0],
        vec![0.0],
        [(-1e6, -1000.0), (-1e6, 20_000.0), (1e6, -1000.0), (1e6, 20_000.0)]
            .map(|(x, h): (f64, f64)| -8.0 + 3e-4 * h - 2e-6 * x)
            .to_vec(),
    )
    .expect("a valid field");
    for (wind, temperature) in
        [(WindModel::default(), None), (sheared_wind(), None), (sheared_wind(), Some(field))]
    {
        for course in [Course::Fixed(1.2), route()] {
            let m = model(ModelParameters {
                wind: wind.clone(),
                course: course.clone(),
                isa_dev_k: 7.0,
                temperature: temperature.clone(),
                ..ModelParameters::nominal()
            });
            for k in 0..25 {
                let (x, u) = points.vertical();
                // On a route, a point whose step (at most 250 m in 1 s) or differences cross a
                // fix would difference across the step in course: away from the fixes only.
                if let Course::Route(r) = &course
                    && r.legs().iter().any(|l| (x[vertical::X] - l.start_m).abs() < 1000.0)
                {
                    continue;
                }
                let (next, a, b) = linearize::discrete_jacobians(&m, &disc, &x, &u, k);
                // The dual pass's real part is the step map to the last bits (dual arithmetic may
                // round differently from f64 in a few operations).
                let plain = step(&m, &disc, &x, &u, k);
                for i in 0..vertical::NX {
                    assert_relative_eq!(next[i], plain[i], max_relative = 4.0 * f64::EPSILON);
                }
                let fd_a = central(&x, &hx, |xp| step(&m, &disc, xp, &u, k));
                let fd_b = central(&u, &hu, |up| step(&m, &disc, &x, up, k));
                assert_jacobian_close(&a, &fd_a, &next, &hx, "A_D");
                assert_jacobian_close(&b, &fd_b, &next, &hu, "B_D");
                let (ac, bc) = linearize::continuous_jacobians(&m, &x, &u, 0.0);
                let f = m.derivative(&x, &u, 0.0);
                assert_jacobian_close(
                    &ac,
                    &central(&x, &hx, |xp| m.derivative(xp, &u, 0.0)),
                    &f,
                    &hx,
                    "A",
                );
                assert_jacobian_close(
                    &bc,
                    &central(&u, &hu, |up| m.derivative(&x, up, 0.0)),
                    &f,
                    &hu,
                    "B",
                );
                checked += 1;
            }
        }
    }
    // Every wind and course was checked at most of its points.
    assert!(checked >= 4 * 20, "{checked} points checked");
    // The 3-DOF model, banked and heading east.
    let full = ThreeDofModel::new(
        ilc_bada::bundled::open_a320().expect("bundled"),
        ModelParameters { wind: sheared_wind(), ..ModelParameters::nominal() },
    );
    let x = [190.0, 1.4, 0.05, 1e4, 2e4, 3500.0, 63_000.0];
    let u = [95e3, 0.3, 0.55];
    let (next, a, b) = linearize::discrete_jacobians(&full, &disc, &x, &u, 3);
    let hx3 = [1e-2, 1e-5, 1e-5, 1.0, 1.0, 0.1, 1.0];
    let hu3 = [10.0, 1e-5, 1e-4];
    let fd_a = central(&x, &hx3, |xp| step(&full, &disc, xp, &u, 3));
    assert_jacobian_close(&a, &fd_a, &next, &hx3, "A_D 3dof");
    let fd_b = central(&u, &hu3, |up| step(&full, &disc, &x, up, 3));
    assert_jacobian_close(&b, &fd_b, &next, &hu3, "B_D 3dof");
}

#[test]
fn rk4_converges_at_fourth_order() {
    let m = model(ModelParameters { wind: sheared_wind(), ..ModelParameters::nominal() });
    let x: [f64; 5] = [150.0, 0.08, 0.0, 1500.0, 65_000.0];
    let u: [f64; 2] = [120e3, 0.7];
    let exact: [f64; 5] = step(&m, &Discretization { dt_s: 8.0, substeps: 256 }, &x, &u, 0);
    let error = |substeps: usize| -> f64 {
        let got: [f64; 5] = step(&m, &Discretization { dt_s: 8.0, substeps }, &x, &u, 0);
        (got[vertical::H] - exact[vertical::H]).abs()
            + (got[vertical::V] - exact[vertical::V]).abs()
    };
    // Halving the step divides the error by 2^4 = 16 for a fourth-order method, once the
    // sub-step (here 2 s and 1 s) is in the asymptotic range; measured 14.1 and 15.2.
    for substeps in [4, 8] {
        let ratio = error(substeps) / error(2 * substeps);
        assert!((12.0..=20.0).contains(&ratio), "error ratio {ratio} at {substeps} sub-steps");
    }
}

#[test]
fn a_rollout_reference_has_no_defect_and_bad_lengths_are_errors() {
    let disc = Discretization::new(1.0);
    let targets = SteadyClimb {
        tas_m_s: 160.0,
        gamma_rad: 0.07,
        speed_gain_per_s: 0.05,
        gamma_gain_per_s: 0.2,
    };
    let ExampleClimb { model: m, states, inputs } =
        example_climb(&disc, &targets, 120).expect("bundled A320");
    assert_eq!(states.len(), 121);
    assert_eq!(states, rollout(&m, &disc, &states[0], &inputs));
    // Independently of `rollout`: the continuous model of Eq. (23) integrated here by a
    // hand-written classical RK4 with each input held over its sample, at 1 s (the step map's
    // own step), 0.5 s and 1/64 s. At 1 s it is the same scheme, so it matches to rounding.
    // The 1/64 s solution is the continuous one to ~(1/64)^4 of the 1 s error; the 1 s error
    // itself is estimated by Richardson extrapolation, 16/15 |x_1 - x_0.5| (RK4 is fourth
    // order), and the step map must be within twice that of the fine solution.
    let integrate = |substeps: usize| {
        let h = 1.0 / substeps as f64;
        let mut x = states[0];
        let mut out = vec![x];
        for (k, u) in inputs.iter().enumerate() {
            for j in 0..substeps {
                let t = k as f64 + j as f64 * h;
                let shift = |x: &[f64; 5], c: f64, d: &[f64; 5]| -> [f64; 5] {
                    std::array::from_fn(|i| x[i] + c * d[i])
                };
                let k1 = m.derivative(&x, u, t);
                let k2 = m.derivative(&shift(&x, h / 2.0, &k1), u, t + h / 2.0);
                let k3 = m.derivative(&shift(&x, h / 2.0, &k2), u, t + h / 2.0);
                let k4 = m.derivative(&shift(&x, h, &k3), u, t + h);
                x = std::array::from_fn(|i| {
                    x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
                });
            }
            out.push(x);
        }
        out
    };
    let (same_step, half_step, fine) = (integrate(1), integrate(2), integrate(64));
    for k in 0..=120 {
        for i in 0..vertical::NX {
            let rounding = 1e-12 * states[k][i].abs().max(1.0);
            assert!(
                (same_step[k][i] - states[k][i]).abs() <= rounding,
                "sample {k} state {i}: {} vs {}",
                same_step[k][i],
                states[k][i]
            );
            let richardson = 16.0 / 15.0 * (same_step[k][i] - half_step[k][i]).abs();
            // The fine solution takes 64 times the steps: rounding accumulates to ~1e-13 of
            // the state over its 7680 steps; allow 1e-10.
            let accumulated = 1e-10 * states[k][i].abs().max(1.0);
            assert!(
                (states[k][i] - fine[k][i]).abs() <= 2.0 * richardson + accumulated,
                "sample {k} state {i}: {} vs the fine {}, error estimate {richardson:e}",
                states[k][i],
                fine[k][i]
            );
        }
    }
    assert!(
        (states[120][vertical::GAMMA] - 0.07).abs() < 0.01 && states[120][vertical::H] > 1900.0
    );
    let lin = linearize::linearize_along(&m, &disc, &states, &inputs).expect("linearises");
    assert_eq!(lin.a.len(), 120);
    // The Jacobian pass evaluates the step map in dual numbers; its real part may differ from
    // the f64 rollout in the last bits only.
    for (k, defect) in lin.defect.iter().enumerate() {
        for (i, d) in defect.iter().enumerate() {
            assert!(
                d.abs() <= 4.0 * f64::EPSILON * states[k + 1][i].abs().max(1.0),
                "defect {k} {i}: {d}"
            );
        }
    }
    assert_eq!(
        linearize::linearize_along(&m, &disc, &states[..10], &inputs),
        Err(LinearizeError::Length { inputs: 120, states: 10 })
    );
}

#[test]
fn output_selection_builds_c_and_d() {
    let all = OutputSelection::all(vertical::NX);
    assert_eq!(all.ny(), 5);
    assert_eq!(all.c_d()[3], vec![0.0, 0.0, 0.0, 1.0, 0.0]);
    let some = OutputSelection::of(vertical::NX, &[vertical::H, vertical::V]).expect("valid");
    assert_eq!(some.c_d(), vec![vec![0.0, 0.0, 0.0, 1.0, 0.0], vec![1.0, 0.0, 0.0, 0.0, 0.0]]);
    assert_eq!(some.d_d(vertical::NU), vec![vec![0.0; 2]; 2]);
    let err = OutputSelection::of(vertical::NX, &[7]).expect_err("no state 7");
    assert_eq!(
        err.to_string(),
        "output selection: state index 7 does not exist (the model has 5 states)"
    );
}

#[test]
fn the_forces_read_the_temperature_field_at_the_states_position() {
    // The field's deviation at a state, given as a uniform isa_dev_k, gives the same
    // derivative there: the field enters only through the air's temperature at (x, h).
    let field = AlongTrackTemperature::new(
        vec![0.0, 100_000.0],
        vec![0.0, 10_000.0],
        vec![0.0],
        vec![-10.0, -4.0, -8.0, 2.0],
    )
    .expect("a valid field");
    let with = model(ModelParameters {
        temperature: Some(field.clone()),
        isa_dev_k: 1.5,
        ..ModelParameters::nominal()
    });
    let mut points = Points(11);
    for _ in 0..20 {
        let (x, u) = points.vertical();
        let dev = 1.5 + field.deviation(x[vertical::X], x[vertical::H]);
        let uniform = model(ModelParameters { isa_dev_k: dev, ..ModelParameters::nominal() });
        let (a, b) = (with.derivative(&x, &u, 0.0), uniform.derivative(&x, &u, 0.0));
        for i in 0..vertical::NX {
            assert_relative_eq!(a[i], b[i], max_relative = 1e-14);
        }
    }
}
