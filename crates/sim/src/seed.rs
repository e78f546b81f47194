//! Seeds: one per flight from a campaign seed, and one generator per noise source of a
//! flight, all by SplitMix64 and the portable PCG-64 generator.

use rand_pcg::Pcg64;
use rand_pcg::rand_core::SeedableRng;

/// The SplitMix64 output function (Steele, Lea and Flood, 2014) applied to `x`: add the
/// golden-ratio increment, then the variant-13 finaliser. A bijection of `u64`, so distinct
/// inputs give distinct outputs, and neighbouring inputs give unrelated ones.
pub fn splitmix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The seed of flight `flight` (0-based) of a campaign: `splitmix64(splitmix64(campaign_seed)
/// ^ flight)`.
///
/// For one campaign seed the map from `flight` to seed is a bijection (an XOR with a
/// constant, then the bijective SplitMix64), so every flight of a campaign gets its own seed;
/// the inner SplitMix64 keeps campaigns with neighbouring seeds from sharing flight seeds in
/// any structured way. Pass the result to [`crate::Simulator::fly`].
pub fn flight_seed(campaign_seed: u64, flight: usize) -> u64 {
    splitmix64(splitmix64(campaign_seed) ^ flight as u64)
}

/// The independent noise sources of one flight, each with its own generator.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Source {
    /// The flight's temperature deviation and wind scale.
    Atmosphere,
    /// The two gust channels.
    Gust,
    /// The measurement noise.
    Measurement,
    /// The step of the drift of the repetitive truth into this flight ([`crate::DriftSettings`]).
    Drift,
    /// The flight's initial-state deviation at the gate
    /// ([`crate::NoiseSettings::initial_state_std`]).
    InitialState,
    /// The error of the reported air temperature ([`crate::NoiseSettings::temperature_std_k`]).
    AirData,
    /// The error of the reported wind ([`crate::NoiseSettings::wind_std_m_s`]).
    Downlink,
}

impl Source {
    /// An arbitrary, distinct tag per source (the digits of pi, e and sqrt 2).
    fn tag(self) -> u64 {
        match self {
            Source::Atmosphere => 0x243F_6A88_85A3_08D3,
            Source::Gust => 0xB7E1_5162_8AED_2A6A,
            Source::Measurement => 0x6A09_E667_F3BC_C908,
            // The next 64 bits of the fractional digits of pi.
            Source::Drift => 0x1319_8A2E_0370_7344,
            // And the 64 bits after those. A new source gets a new tag and a generator of its
            // own, so the draws of the others do not change.
            Source::InitialState => 0xA409_3822_299F_31D0,
            // And the 64 after those.
            Source::AirData => 0x082E_FA98_EC4E_6C89,
            // And the 64 after those.
            Source::Downlink => 0x4528_21E6_38D0_1377,
        }
    }
}

/// The generator of one noise source of the flight with seed `flight_seed`.
///
/// One generator per source means that, for a given seed, a source's draws do not depend on
/// the settings of the others (common random numbers: doubling a standard deviation doubles
/// that noise and leaves the rest unchanged).
pub(crate) fn source_rng(flight_seed: u64, source: Source) -> Pcg64 {
    Pcg64::seed_from_u64(splitmix64(flight_seed ^ source.tag()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashSet;

    #[test]
    fn splitmix64_matches_the_reference_sequence() {
        // The first outputs of the reference SplitMix64 generator seeded with 0 (state
        // advanced by the increment each call): the published test vector.
        let mut state = 0u64;
        let mut next = || {
            let out = splitmix64(state);
            state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
            out
        };
        assert_eq!(next(), 0xE220_A839_7B1D_CDAF);
        assert_eq!(next(), 0x6E78_9E6A_A1B9_65F4);
        assert_eq!(next(), 0x06C4_5D18_8009_454F);
    }

    #[test]
    fn flight_seeds_are_distinct() {
        let seeds: HashSet<u64> = (0..10_000).map(|f| flight_seed(42, f)).collect();
        assert_eq!(seeds.len(), 10_000);
        // And they differ from campaign to campaign.
        assert_ne!(flight_seed(42, 0), flight_seed(43, 0));
    }
}
