//! The unit tests' random numbers: a seeded xorshift64 stream of uniform f64 in [−1, 1)
//! (deterministic, so a failure names a reproducible case).

/// Uniform f64 in [−1, 1) from the xorshift64 state `seed` (nonzero).
pub(crate) fn uniform(seed: u64) -> impl FnMut() -> f64 {
    let mut s = seed;
    move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
}
