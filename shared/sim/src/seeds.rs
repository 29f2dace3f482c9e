//! Seeds for the independent random streams of a trial, derived from one
//! number so that a trial is reproducible alone, whatever ran before it.

/// SplitMix64's finaliser: a bijective mix, so distinct inputs stay distinct.
pub fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The seed of stream `stream` of trial `trial` under base seed `base`.
pub fn derive(base: u64, trial: u64, stream: u64) -> u64 {
    mix(mix(mix(base) ^ trial) ^ stream)
}

/// Streams of one trial.
pub mod stream {
    pub const FILTER: u64 = 1;
    pub const PARTICIPANT: u64 = 2;
    pub const MOCAP: u64 = 3;
    pub const SPEECH: u64 = 4;
    pub const TARGET: u64 = 5;
    /// The camera's reading of a pointing hand.
    pub const POINTING: u64 = 6;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_and_trials_get_distinct_seeds() {
        let a = derive(7, 0, stream::FILTER);
        assert_ne!(a, derive(7, 1, stream::FILTER));
        assert_ne!(a, derive(7, 0, stream::MOCAP));
        assert_ne!(a, derive(8, 0, stream::FILTER));
        assert_eq!(a, derive(7, 0, stream::FILTER));
    }
}
