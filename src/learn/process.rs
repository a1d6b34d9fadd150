//! The processing phase of a U-Tree (after every `process_every`
//! episodes): re-value the samples of the leaves that received new ones
//! (`V(T)`, eq. 1), find each leaf's best candidate split, and split it
//! when the candidate's score beats the threshold.

use super::UTree;
use crate::error::Result;
use crate::split::{Candidate, Criterion, SplitParams, Splitter};
use crate::tree::{ChildQ, LeafId, SampleStore, Tree};
use serde::{Deserialize, Serialize};

/// Counters of the processing phases.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct ProcessStats {
    /// Leaf evaluations (split searches).
    pub evaluations: u64,
    /// Splits made.
    pub splits: u64,
    /// Samples re-valued.
    pub values: u64,
}

/// The best candidate of `leaf`'s samples with values `values` (one split
/// search; a free function so that the values may be a field of the
/// learner).
fn search<C: Criterion, S: SampleStore>(
    splitter: &mut Splitter,
    tree: &Tree<S>,
    params: &SplitParams,
    criterion: &mut C,
    leaf: LeafId,
    values: &[f64],
) -> Option<Candidate> {
    let block = &tree.leaf(leaf).samples;
    splitter.best_split(tree.spec(), tree.coder(), params, criterion, block, values)
}

impl<C: Criterion, S: SampleStore> UTree<C, S> {
    /// The split threshold in effect: the parameters', else the
    /// criterion's default for this store.
    pub fn threshold(&self) -> f64 {
        self.params
            .threshold
            .unwrap_or_else(|| self.criterion.default_threshold(S::KIND))
    }

    /// Evaluate one leaf now: re-value its samples and find its best
    /// candidate (no split is made).
    pub fn evaluate_leaf(&mut self, leaf: LeafId) -> Option<Candidate> {
        self.revalue(leaf);
        self.best_candidate(leaf)
    }

    /// `V(T)` of every sample of `leaf`, into `self.values`.
    fn revalue(&mut self, leaf: LeafId) {
        self.tree.sample_values(leaf, self.params.gamma, &mut self.values);
        self.stats.values += self.values.len() as u64;
    }

    /// The best candidate of `leaf` on the values just computed.
    fn best_candidate(&mut self, leaf: LeafId) -> Option<Candidate> {
        self.stats.evaluations += 1;
        search(
            &mut self.splitter,
            &self.tree,
            &self.params.split,
            &mut self.criterion,
            leaf,
            &self.values,
        )
    }

    /// Per side of candidate `c` of `leaf` and per action, the mean of the
    /// sample values just computed (`None` below `min_side` samples).
    fn side_means(&self, leaf: LeafId, c: &Candidate) -> [Vec<Option<f64>>; 2] {
        let block = &self.tree.leaf(leaf).samples;
        let coder = self.tree.coder();
        self.action_means(leaf, |i| usize::from(block.feature(coder, i, c.feature) > c.threshold))
    }

    /// Per group (`group` maps a sample's slot to one of `G` groups) and per
    /// action, the mean of the sample values just computed over the
    /// group's samples of that action (`None` below `min_side` samples).
    fn action_means<const G: usize>(&self, leaf: LeafId, group: impl Fn(usize) -> usize) -> [Vec<Option<f64>>; G] {
        let a = self.tree.n_actions();
        let block = &self.tree.leaf(leaf).samples;
        let (mut sum, mut n) = (vec![[0.0; G]; a], vec![[0usize; G]; a]);
        for (i, &v) in self.values.iter().enumerate() {
            let (act, g) = (block.action(i), group(i));
            sum[act][g] += v;
            n[act][g] += 1;
        }
        let min = self.params.split.min_side.max(1);
        std::array::from_fn(|g| {
            (0..a)
                .map(|x| (n[x][g] >= min).then(|| sum[x][g] / n[x][g] as f64))
                .collect()
        })
    }

    /// Set `leaf`'s Q-values to `means`, keeping its own where a mean is
    /// missing.
    fn set_row_from_means(&mut self, leaf: LeafId, means: &[Option<f64>]) {
        let row: Vec<f64> = self
            .tree
            .q(leaf)
            .iter()
            .zip(means)
            .map(|(&q, m)| m.unwrap_or(q))
            .collect();
        self.tree.set_q_row(leaf, &row);
    }

    /// The processing phase: evaluate every leaf that received samples since
    /// its last evaluation and holds at least `min_leaf_samples`; split it
    /// when its best score exceeds the threshold. Returns the splits made.
    pub fn process(&mut self) -> Result<usize> {
        let threshold = self.threshold();
        let mut pending = std::mem::take(&mut self.dirty);
        pending.sort_unstable();
        let mut splits = 0;
        for &leaf in &pending {
            self.queued[leaf as usize] = false;
            // A leaf below min_leaf_samples or with too few fresh samples
            // keeps its count and is queued again by its next sample.
            let l = self.tree.leaf(leaf);
            let due =
                l.fresh >= self.params.extensions.reevaluate_after && l.samples.len() >= self.params.min_leaf_samples;
            if !due {
                continue;
            }
            self.tree.mark_evaluated(leaf);
            // A full tree is not evaluated: no candidate could be split.
            if self
                .params
                .extensions
                .max_leaves
                .is_some_and(|m| self.tree.n_leaves() >= m)
            {
                continue;
            }
            self.revalue(leaf);
            if let Some(c) = self.best_candidate(leaf) {
                if c.score.value > threshold {
                    let means =
                        (self.params.extensions.child_q == ChildQ::SampleMean).then(|| self.side_means(leaf, &c));
                    let (l, r) = self.tree.split(
                        leaf,
                        c.feature,
                        c.threshold,
                        c.score.value,
                        self.params.extensions.child_q,
                    )?;
                    if let Some([ml, mr]) = means {
                        self.set_row_from_means(l, &ml);
                        self.set_row_from_means(r, &mr);
                    }
                    self.queued.push(false);
                    splits += 1;
                }
            }
        }
        self.stats.splits += splits as u64;
        Ok(splits)
    }
}
