//! The starting grid of a tree ([`Extensions::initial_bins`](super::Extensions::initial_bins)):
//! the flat table's partition ([`Discretizer`]) as the tree's first leaves.

use super::{Discretizer, UTree};
use crate::env::EnvSpec;
use crate::error::{Error, Result};
use crate::split::Criterion;
use crate::tree::{ChildQ, LeafId, SampleStore, Tree, TreeView};

/// Most leaves a starting grid (`initial_bins`) may have.
pub const MAX_GRID_LEAVES: u64 = 1 << 20;

/// The flat table's grid with `bins` bins, as a starting partition (`None`
/// when it has more than [`MAX_GRID_LEAVES`] cells).
fn grid(spec: &EnvSpec, bins: usize) -> Option<Discretizer> {
    Discretizer::new(spec, bins)
        .ok()
        .filter(|g| g.cells() <= MAX_GRID_LEAVES)
}

/// Cut a one-leaf `tree` into the flat table's grid with `bins` bins per
/// continuous feature (nothing with `bins = 0`).
pub(super) fn seed_grid<S: SampleStore>(tree: &mut Tree<S>, spec: &EnvSpec, bins: usize) -> Result<()> {
    if bins == 0 {
        return Ok(());
    }
    let Some(grid) = grid(spec, bins) else {
        return Err(Error::param(
            "initial_bins",
            bins,
            format!("the starting grid would have more than {MAX_GRID_LEAVES} leaves; use fewer bins or features"),
        ));
    };
    for f in 0..spec.n_features() {
        let cuts = grid.cuts(f);
        for leaf in 0..tree.n_leaves() as LeafId {
            // The left child keeps the leaf's id: cut the right part again.
            let mut rest = leaf;
            for &t in &cuts {
                rest = tree.split(rest, f, t, 0.0, ChildQ::CopyParent)?.1;
            }
        }
    }
    Ok(())
}

impl<C: Criterion, S: SampleStore> UTree<C, S> {
    /// Splits of the starting grid (`initial_bins`; 0 for the paper's
    /// one-leaf start), made before any sample, with score 0.
    pub fn grid_splits(&self) -> usize {
        self.grid().map_or(0, |g| g.cells() as usize - 1)
    }
    /// How many of the learned splits (not the starting grid's) test each
    /// feature (index = feature).
    pub fn learned_split_counts(&self) -> Vec<usize> {
        let mut counts = self.tree.split_counts();
        if let Some(g) = self.grid() {
            // Feature f of the grid was cut `k - 1` times in every cell of
            // the features before it.
            let mut cells = 1;
            for (c, k) in counts.iter_mut().zip(g.shape()) {
                *c -= cells * (k as usize - 1);
                cells *= k as usize;
            }
        }
        counts
    }
    /// The starting grid, if the tree had one.
    fn grid(&self) -> Option<Discretizer> {
        (self.params.extensions.initial_bins > 0)
            .then(|| grid(self.tree.spec(), self.params.extensions.initial_bins))
            .flatten()
    }
}
