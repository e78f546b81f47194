//! Monte Carlo statistics over independent campaigns: the mean and the 10 % and 90 %
//! quantiles of each per-flight metric.

use ilc_dynamics::vertical::{CL, THRUST};

use super::run::{AchievableFloor, CampaignResult, EventRecord, FlightRecord, FlightSummary};

/// Mean and 10/90 % band of one metric at one flight.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Band {
    /// Mean over the campaigns.
    pub mean: f64,
    /// 10 % quantile.
    pub p10: f64,
    /// 90 % quantile.
    pub p90: f64,
}

/// The quantile `q` of sorted finite values by linear interpolation between order statistics.
fn quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let position = q * (sorted.len() - 1) as f64;
    let (low, high) = (position.floor() as usize, position.ceil() as usize);
    sorted[low] + (position - low as f64) * (sorted[high] - sorted[low])
}

impl Band {
    /// The band of `values` (non-finite values are left out).
    pub fn of(values: impl IntoIterator<Item = f64>) -> Self {
        let mut sorted: Vec<f64> = values.into_iter().filter(|v| v.is_finite()).collect();
        sorted.sort_by(f64::total_cmp);
        let mean = if sorted.is_empty() {
            f64::NAN
        } else {
            sorted.iter().sum::<f64>() / sorted.len() as f64
        };
        Self { mean, p10: quantile(&sorted, 0.1), p90: quantile(&sorted, 0.9) }
    }
}

/// Per-flight bands over the campaigns of a Monte Carlo run.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct FlightBands {
    /// Flight index, from 1.
    pub j: usize,
    /// e_w (Eq. (24)).
    pub weighted_error: Band,
    /// Final altitude error, m.
    pub final_alt_error_m: Band,
    /// Fuel, kg.
    pub fuel_kg: Band,
    /// The applied thrust's total variation, N
    /// ([`crate::campaign::run::total_variation`]).
    pub thrust_variation_n: Band,
    /// The applied lift coefficient's total variation.
    pub cl_variation: Band,
    /// Update time, ms.
    pub update_ms: Band,
    /// The campaigns in which this flight failed (stopped early): the bands leave them out,
    /// so they are counted here.
    pub failed: usize,
    /// The campaigns in which this flight's true aircraft exceeded its own `V_MO` or `M_MO`.
    pub overspeed: usize,
    /// ... and in which it reached the overspeed warning (`V_MO` + 4 kt or `M_MO` + 0.006,
    /// [`crate::campaign::run::EventRecord::is_overspeed_warning`]).
    pub overspeed_warning: usize,
    /// The achievable floor of this flight (of its repetitive truth, which differs from
    /// flight to flight only when the truth drifts).
    pub achievable_floor: Band,
}

/// The Monte Carlo summary: per-flight bands and the band of the noise floor.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct MonteCarlo {
    /// Number of campaigns.
    pub seeds: usize,
    /// Per-flight bands.
    pub flights: Vec<FlightBands>,
    /// The noise floor's band over the campaigns.
    pub noise_floor: Band,
    /// The achievable floor's band over the campaigns (of each campaign's mean over its
    /// flights).
    pub achievable_floor: Band,
    /// Whether the achievable floor converged in every campaign.
    pub achievable_floor_converged: bool,
    /// The achievable floor's solves that did not converge, in any campaign.
    pub achievable_floor_not_converged: Vec<UnconvergedFloor>,
}

/// An achievable floor's solve that did not converge, in one campaign of a Monte Carlo run.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct UnconvergedFloor {
    /// The campaign (0-based, as its checkpoints count them).
    pub campaign: usize,
    /// The flight whose truth it solved for (with drift), or none: every flight's.
    pub flight: Option<usize>,
    /// Why it stopped.
    pub status: String,
    /// Its Gauss-Newton iterations.
    pub iterations: usize,
    /// The relative change of e_w at its last step.
    pub last_change: f64,
}

/// What the bands of one campaign are made of: its flights and its two floors.
#[derive(Clone, Copy)]
pub struct Run<'a> {
    /// The campaign's flights.
    pub flights: &'a [FlightRecord],
    /// Its noise floor.
    pub noise_floor: f64,
    /// Its achievable floor.
    pub achievable_floor: &'a AchievableFloor,
}

impl<'a> From<&'a CampaignResult> for Run<'a> {
    fn from(r: &'a CampaignResult) -> Self {
        Self {
            flights: &r.flights,
            noise_floor: r.noise_floor,
            achievable_floor: &r.achievable_floor,
        }
    }
}

impl MonteCarlo {
    /// The bands of `runs` (each a campaign with the same number of flights).
    pub fn of(runs: &[CampaignResult]) -> Self {
        Self::of_runs(&runs.iter().map(Run::from).collect::<Vec<_>>())
    }

    /// The bands of `runs` (each a campaign with the same number of flights), from their
    /// flights and floors alone (a sweep's points, whose campaigns are kept without their
    /// references).
    pub fn of_runs(runs: &[Run<'_>]) -> Self {
        let flights = runs.first().map_or(0, |r| r.flights.len());
        let band = |f: &dyn Fn(&Run<'_>) -> f64| Band::of(runs.iter().map(f));
        Self {
            seeds: runs.len(),
            flights: (0..flights)
                .map(|i| {
                    // The number of campaigns whose flight i satisfies `f`.
                    let count = |f: &dyn Fn(&FlightSummary) -> bool| {
                        runs.iter().filter(|r| f(&r.flights[i].summary)).count()
                    };
                    let any_event = |f: fn(&EventRecord) -> bool| {
                        count(&|s: &FlightSummary| s.envelope_events.iter().any(f))
                    };
                    FlightBands {
                        j: i + 1,
                        weighted_error: band(&|r| r.flights[i].summary.weighted_error),
                        final_alt_error_m: band(&|r| r.flights[i].summary.final_alt_error_m),
                        fuel_kg: band(&|r| r.flights[i].summary.fuel_kg),
                        thrust_variation_n: band(&|r| r.flights[i].summary.input_variation[THRUST]),
                        cl_variation: band(&|r| r.flights[i].summary.input_variation[CL]),
                        update_ms: band(&|r| r.flights[i].summary.update_ms),
                        failed: count(&|s: &FlightSummary| s.failed),
                        overspeed: any_event(EventRecord::is_overspeed),
                        overspeed_warning: any_event(EventRecord::is_overspeed_warning),
                        achievable_floor: band(&|r| r.achievable_floor.of_flight(i + 1)),
                    }
                })
                .collect(),
            noise_floor: band(&|r| r.noise_floor),
            achievable_floor: band(&|r| r.achievable_floor.mean),
            achievable_floor_converged: runs.iter().all(|r| r.achievable_floor.converged()),
            achievable_floor_not_converged: runs
                .iter()
                .enumerate()
                .flat_map(|(campaign, r)| {
                    let per_flight = r.achievable_floor.solves.len() > 1;
                    r.achievable_floor.solves.iter().enumerate().filter(|(_, s)| !s.converged).map(
                        move |(i, s)| UnconvergedFloor {
                            campaign,
                            flight: per_flight.then_some(i + 1),
                            status: s.status.clone(),
                            iterations: s.iterations,
                            last_change: s.last_change,
                        },
                    )
                })
                .collect(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::campaign::run::{FlightRecord, FlightSummary};

    #[test]
    fn bands_are_the_mean_and_the_interpolated_quantiles() {
        // 0..=10: the 10 % quantile is 1, the 90 % one 9, the mean 5.
        let band = Band::of((0..=10).map(f64::from));
        assert_eq!((band.mean, band.p10, band.p90), (5.0, 1.0, 9.0));
        // Between order statistics: 4 values, q = 0.1 -> position 0.3.
        let band = Band::of([4.0, 1.0, 3.0, 2.0]);
        assert!((band.p10 - 1.3).abs() < 1e-12 && (band.p90 - 3.7).abs() < 1e-12);
        assert!(Band::of([f64::NAN]).mean.is_nan());
    }

    /// A campaign of two flights, e_w 1 and 2; with `fail_second`, the second failed.
    fn run(fail_second: bool) -> CampaignResult {
        let flight = |j: usize, failed: bool| FlightRecord {
            summary: FlightSummary {
                j,
                weighted_error: if failed { f64::NAN } else { j as f64 },
                rms: [0.0; 5],
                max_abs: [0.0; 5],
                final_alt_error_m: 0.0,
                fuel_kg: 0.0,
                input_variation: [0.0; 2],
                waypoint_time_errors_s: Vec::new(),
                update_status: "solved".into(),
                update_iterations: 1,
                update_ms: 0.0,
                envelope_events: Vec::new(),
                stopped: None,
                failed,
                has_handed_reference: !failed,
                thrust_effectiveness: None,
            },
            trajectory: None,
        };
        CampaignResult {
            flights: vec![flight(1, false), flight(2, fail_second)],
            noise_floor: 1.0,
            noise_floor_flights: vec![1.0],
            achievable_floor: crate::campaign::run::AchievableFloor::constant(1.5, 2),
            reference: ilc_planner::Reference { dt_s: 1.0, states: Vec::new(), inputs: Vec::new() },
            waypoints: Vec::new(),
        }
    }

    #[test]
    fn failed_flights_are_counted_beside_the_bands_that_leave_them_out() {
        let mc = MonteCarlo::of(&[run(false), run(true), run(true)]);
        assert_eq!((mc.flights[0].failed, mc.flights[1].failed), (0, 2));
        // The second flight's band holds the one campaign in which it completed.
        assert_eq!(mc.flights[1].weighted_error, Band { mean: 2.0, p10: 2.0, p90: 2.0 });
    }

    #[test]
    fn overspeeds_are_the_campaigns_whose_true_aircraft_exceeded_v_mo_or_m_mo() {
        use crate::campaign::run::EventRecord;
        let event = |limit: &str, kind: &str| EventRecord {
            limit: limit.into(),
            kind: kind.into(),
            first_sample: 3,
            last_sample: 4,
            worst_sample: 4,
            worst_excess: 0.5,
        };
        let with = |events: Vec<EventRecord>| {
            let mut r = run(false);
            r.flights[1].summary.envelope_events = events;
            r
        };
        let runs = [
            with(vec![event("V_MO", "exceeded"), event("M_MO", "exceeded")]),
            with(vec![event("M_MO", "exceeded")]),
            // Not overspeeds: another limit, and the engine at its maximum.
            with(vec![event("V_min", "exceeded"), event("thrust_max", "saturated")]),
            with(Vec::new()),
        ];
        let mc = MonteCarlo::of(&runs);
        assert_eq!((mc.flights[0].overspeed, mc.flights[1].overspeed), (0, 2));
    }
}
