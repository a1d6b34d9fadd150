//! Helpers shared by the integration tests.

use utree::prelude::*;
use utree_envs::grid::GridFootball;

/// A SANDS tree on the unbiased store with split threshold `threshold`,
/// the other parameters at their defaults.
pub fn sands_agent(env: &GridFootball, threshold: f64) -> UTree<Sands, UnbiasedStore> {
    let p = UTreeParams::new().threshold(threshold).check().unwrap();
    UTree::new(env.spec(), p, Sands::new(0.1).unwrap()).unwrap()
}
