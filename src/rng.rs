//! Seeding. utree never touches a global RNG: every random draw comes from an
//! explicit [`Rng`] that the caller seeds, so the same seed gives bit-identical
//! runs whatever the thread count.
//!
//! **The generator** is ChaCha with 12 rounds ([`rand::rngs::ChaCha12Rng`]),
//! named after its algorithm: unlike rand's `StdRng`, whose algorithm may
//! change between rand versions, a named generator keeps its stream, so a
//! published seed replays. A 64-bit seed is expanded to ChaCha's 256-bit key
//! by [`SeedableRng::seed_from_u64`] (rand's PCG32 expansion).
//!
//! **Seeds are derived, never reused**: a run's seed gives one stream for the
//! environment and one for the agent ([`run_rngs`]), each the SplitMix64 hash
//! of the seed folded with the bytes of the stream's name ([`derive_seed`]);
//! experiment harnesses derive each run's seed the same way from its
//! coordinates (method, task, run index).
//!
//! An [`Env`](crate::env::Env) draws with the traits re-exported here
//! ([`RngExt`] for `random_range`, `random`, `random_bool`), so it needs no
//! dependency of its own on `rand`:
//!
//! ```
//! use utree::rng::{rng_from_seed, RngExt};
//! let mut rng = rng_from_seed(7);
//! let die: u32 = rng.random_range(1..=6);
//! assert!((1..=6).contains(&die));
//! ```

pub use rand::{Rng as RngCore, RngExt, SeedableRng};

/// The random number generator used everywhere in utree: ChaCha12, portable
/// across platforms and stable across rand versions.
pub type Rng = rand::rngs::ChaCha12Rng;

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

#[cfg(test)]
mod tests {
    use super::*;

    /// The stream of a seed is part of the published results: if this test
    /// fails, the generator (or its seeding) changed and every committed
    /// figure would stop replaying.
    #[test]
    fn a_seed_replays_the_same_stream() {
        let mut rng = rng_from_seed(1);
        let first: Vec<u64> = (0..3).map(|_| rng.next_u64()).collect();
        assert_eq!(first, [17971643333364160609, 12751046405260142922, 7894741264938617306]);
    }

    #[test]
    fn derived_streams_differ() {
        assert_ne!(derive_seed(1, "env"), derive_seed(1, "agent"));
        assert_ne!(derive_seed(1, "env"), derive_seed(2, "env"));
        assert_eq!(derive_seed(5, "env"), derive_seed(5, "env"));
    }
}
