//! The air's temperature along the reference, learned from the flights
//! (`learning.air_temperature = "measured"`): the offset of the true air's temperature from
//! the learner's model's, per sample, which the envelope rows of Eq. (22) read.
//!
//! Each flight reports the static air temperature at every sample
//! ([`ilc_sim::Flight::measured_temperature_k`]). At its measured position the learner's
//! model has its own temperature (ISA, or the forecast's); the difference
//! `z(k) = T_reported(k) - T_model(x_meas(k), h_meas(k))` is a measurement of a repetitive
//! disturbance of its own, the offset `delta(k)`, plus the flight's own variation and the
//! sensor's error. It is estimated, `k = 0..=N`, by the filter of Eqs. (13)-(14) with
//! `C = 1` (scalar per sample): `P0`, `Omega` and `M` are `learning.temperature_std_k`, so a
//! drifting temperature keeps its gain. The offset is a function of the sample, as the
//! disturbance of Eq. (13) is: flights that track the reference pass each sample where the
//! reference does.
//!
//! Before a solve, the rows of the limits that read the temperature take the estimate
//! (`ilc_update::envelope::temperature_tightening`): `M_MO` and `V_MO` then bound the Mach
//! number and the airspeed in the air the aircraft flies in. On a day 15 K colder than the
//! model the Mach number at the reference's top of climb (10 km) is 3.5 % higher than the
//! model's, 0.029 at `M_MO` = 0.82: the true aircraft overspeeds by that where the learner,
//! in its model's air, is at the limit.

use anyhow::{Context, Result};
use faer::Col;
use ilc_atmosphere::isa;
use ilc_dynamics::VerticalModel;
use ilc_dynamics::vertical::{H, X};
use ilc_estimation::{Covariance, KalmanFilter, KalmanSettings};
use ilc_sim::Flight;

/// The filter of the offset at `samples` samples (`N + 1`), from `std_k` = `P0`, `Omega`,
/// `M` (K), with no offset as its first guess.
pub(super) fn filter(samples: usize, std_k: &[f64; 3]) -> Result<KalmanFilter> {
    let [p0, omega, measurement] = std_k.map(|s| Covariance::from_std(&[s]));
    let settings = KalmanSettings::new(p0?, omega?, measurement?);
    let c = faer::Mat::from_fn(1, 1, |_, _| 1.0);
    KalmanFilter::block(samples, c.as_ref(), &settings, Col::zeros(samples).as_ref())
        .context("the filter of the air's temperature")
}

/// A complete flight's measurement of the offset, `k = 0..=N`: the temperature it reported
/// less the model's at its measured position, K.
pub(super) fn measurement(model: &VerticalModel, flight: &Flight) -> Col<f64> {
    Col::from_fn(flight.measured.len(), |k| {
        let x = &flight.measured[k];
        let model_k = isa::temperature(x[H], model.params.isa_dev_at(x[X], x[H]));
        flight.measured_temperature_k[k] - model_k
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use ilc_dynamics::ModelParameters;
    use ilc_sim::{NoiseSettings, Scenario, Simulator};

    #[test]
    fn a_flight_in_air_colder_than_the_model_measures_the_difference_at_every_sample() {
        let aircraft = ilc_bada::bundled::open_a320().expect("bundled");
        let disc = ilc_dynamics::Discretization::new(1.0);
        let climb = ilc_dynamics::reference::example_climb(
            &disc,
            &ilc_dynamics::reference::EXAMPLE_TARGETS,
            200,
        )
        .expect("bundled");
        // The truth is ISA-12; the model ISA+3: the offset is -15 K wherever the aircraft is.
        let truth = ModelParameters { isa_dev_k: -12.0, ..ModelParameters::nominal() };
        let noise = NoiseSettings {
            measurement_std: [0.3, 5e-4, 10.0, 5.0, 10.0],
            ..NoiseSettings::none()
        };
        let sim = Simulator::new(aircraft.clone(), Scenario { truth, noise }, disc).expect("valid");
        let flight = sim.fly(&climb.states[0], &climb.inputs, 7);
        let model = VerticalModel::new(
            aircraft,
            ModelParameters { isa_dev_k: 3.0, ..ModelParameters::nominal() },
        );
        let z = measurement(&model, &flight);
        assert_eq!(z.nrows(), 201);
        // The altitude's measurement error (5 m) moves ISA's temperature by 0.0065 K/m.
        for k in 0..z.nrows() {
            assert!((z[k] + 15.0).abs() < 0.0065 * 30.0, "sample {k}: {}", z[k]);
        }
        // One flight takes the filter from no offset most of the way: the gain of Eq. (14)
        // is (P0 + Omega) / (P0 + Omega + M) with P0 = 100, Omega = 0.01, M = 1 K^2.
        let mut filter = filter(201, &[10.0, 0.1, 1.0]).expect("valid");
        filter.update(z.as_ref()).expect("finite");
        let (estimate, gain) = (filter.estimate(), 100.01 / 101.01);
        for k in 0..z.nrows() {
            assert!((estimate[k] - gain * z[k]).abs() < 1e-12, "sample {k}: {}", estimate[k]);
        }
    }
}
