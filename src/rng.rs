//! Seeding. utree never touches a global RNG: every random draw comes from an
//! explicit [`Rng`] that the caller seeds, so the same seed gives bit-identical
//! runs whatever the thread count.

use rand::SeedableRng;

/// The random number generator used everywhere in utree (ChaCha12, portable
/// and reproducible across platforms).
pub type Rng = rand::rngs::StdRng;

/// A generator seeded from a 64-bit seed.
pub fn rng_from_seed(seed: u64) -> Rng {
    Rng::seed_from_u64(seed)
}

/// SplitMix64 finaliser: a well-mixed 64-bit hash of `x`.
pub fn splitmix64(mut x: u64) -> u64 {
    x = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    x = (x ^ (x >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    x ^ (x >> 31)
}

/// Derive an independent seed for a named stream (e.g. "env", "agent") or a
/// tuple of run coordinates, so that runs never share random streams.
pub fn derive_seed(seed: u64, stream: &str) -> u64 {
    let mut h = splitmix64(seed);
    for b in stream.bytes() {
        h = splitmix64(h ^ u64::from(b));
    }
    h
}

/// The pair of generators a training run uses: one for the environment, one
/// for the agent (exploration, sample replacement).
pub fn run_rngs(seed: u64) -> (Rng, Rng) {
    (
        rng_from_seed(derive_seed(seed, "env")),
        rng_from_seed(derive_seed(seed, "agent")),
    )
}
