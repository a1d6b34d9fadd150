//! The processing phase of a U-Tree (after every `process_every`
//! episodes): re-value the samples of the leaves that received new ones
//! (`V(T)`, eq. 1), find each leaf's best candidate split, and split it
//! when the candidate's score beats the threshold.

use super::UTree;
use crate::error::Result;
use crate::rng::{derive_seed, splitmix64};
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
    /// Noise yardsticks computed (each `noise_permutations` sweeps of one
    /// feature).
    #[serde(default)]
    pub noise_tests: u64,
}

/// Visits of a leaf after which its noise yardstick is computed again.
pub(crate) const YARDSTICK_REFRESH: u64 = 64;

/// What a split search of a leaf looks at.
#[derive(Clone, Copy)]
enum Scope {
    /// Every feature; only candidates scoring above this (the threshold)
    /// are wanted.
    Above(f64),
    /// One feature, every candidate.
    Feature(usize),
    /// Every feature, every candidate.
    All,
}

/// The best candidate of `leaf`'s samples with values `values` in `scope`
/// (one split search; a free function so that the values may be a field of
/// the learner).
fn search<C: Criterion, S: SampleStore>(
    splitter: &mut Splitter,
    tree: &Tree<S>,
    params: &SplitParams,
    criterion: &mut C,
    leaf: LeafId,
    values: &[f64],
    scope: Scope,
) -> Option<Candidate> {
    let block = &tree.leaf(leaf).samples;
    let (spec, coder) = (tree.spec(), tree.coder());
    match scope {
        Scope::Above(t) => splitter.best_split_above(spec, coder, params, criterion, block, values, t),
        Scope::Feature(f) => splitter.best_split_where(spec, coder, params, criterion, block, values, |g| g == f),
        Scope::All => splitter.best_split(spec, coder, params, criterion, block, values),
    }
}

/// Permute `values` among the samples of the same action (`actions[j]` is
/// sample `j`'s), in place: every action keeps its values, and so its mean,
/// while any link between a value and the sample's features is gone.
///
/// The permutation is a function of `seed` and of the slots each action
/// holds: within an action the slots are ordered by a hash of
/// `(seed, slot)`, and slot `i` of that order receives the value of the
/// action's `i`-th slot. A leaf is evaluated again after every new sample;
/// with the same seed its permutation stays the same as long as its slots
/// do, so the yardstick moves with the samples, as the real scores do, and
/// a noise split does not get a fresh chance at every evaluation.
pub(crate) fn permute_within_actions(values: &mut [f64], actions: &[u16], n_actions: usize, seed: u64) {
    let mut groups: Vec<Vec<usize>> = vec![Vec::new(); n_actions];
    for (j, &a) in actions.iter().enumerate() {
        groups[a as usize].push(j);
    }
    let mut from = Vec::new();
    for group in &mut groups {
        from.clear();
        from.extend(group.iter().map(|&j| values[j]));
        group.sort_by_key(|&j| splitmix64(seed ^ j as u64));
        for (&j, &v) in group.iter().zip(&from) {
            values[j] = v;
        }
    }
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
        self.unit = self.value_unit();
        self.revalue(leaf);
        self.best_candidate(leaf, Scope::All)
    }

    /// The scale the criteria see the values in: the largest absolute
    /// reward seen so far (1 before any non-zero reward). Dividing the
    /// sample values by it makes every criterion's score, and so the tree,
    /// independent of the unit of the rewards.
    pub fn reward_scale(&self) -> f64 {
        if self.reward_scale > 0.0 {
            self.reward_scale
        } else {
            1.0
        }
    }

    /// The unit the criteria see the values in: the reward scale, or with
    /// [`Extensions::span_unit`](super::Extensions::span_unit) the larger
    /// of it and the span of the leaves' greedy values (largest minus
    /// smallest `max_a Q(S, a)`).
    pub fn value_unit(&self) -> f64 {
        let r = self.reward_scale();
        if !self.params.extensions.span_unit {
            return r;
        }
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for l in 0..self.tree.n_leaves() as LeafId {
            let v = self.tree.max_q(l);
            lo = lo.min(v);
            hi = hi.max(v);
        }
        r.max(hi - lo)
    }

    /// `V(T)` of every sample of `leaf`, in units of the phase's value unit
    /// ([`Self::value_unit`]), into `self.values`.
    fn revalue(&mut self, leaf: LeafId) {
        self.tree.sample_values(leaf, self.params.gamma, &mut self.values);
        let scale = self.unit;
        if scale != 1.0 {
            for v in &mut self.values {
                *v /= scale;
            }
        }
        self.stats.values += self.values.len() as u64;
    }

    /// The best candidate of `leaf` in `scope` on the values just computed
    /// (no yardstick).
    fn best_candidate(&mut self, leaf: LeafId, scope: Scope) -> Option<Candidate> {
        self.stats.evaluations += 1;
        search(
            &mut self.splitter,
            &self.tree,
            &self.params.split,
            &mut self.criterion,
            leaf,
            &self.values,
            scope,
        )
    }

    /// The candidate `leaf` splits on, if any: the best of the features'
    /// best candidates ([`Splitter::per_feature`], one search) that beats the
    /// threshold and, on a continuous feature, beats it by the noise
    /// yardstick too ([`Self::yardstick`]); a feature that fails the
    /// yardstick gives way to the next best.
    fn chosen_candidate(&mut self, leaf: LeafId, threshold: f64) -> Option<Candidate> {
        let best = self.best_candidate(leaf, Scope::Above(threshold))?;
        let permutations = self.params.extensions.noise_permutations;
        if permutations == 0 {
            return Some(best);
        }
        // Early evaluations (a patient leaf below min_leaf_samples) test
        // every feature; full leaves only the continuous ones.
        let early = self.tree.leaf(leaf).samples.len() < self.params.min_leaf_samples;
        // The features' best candidates above the threshold, best first
        // (ties: lower feature).
        let mut cands: Vec<Candidate> = self.splitter.per_feature().iter().flatten().copied().collect();
        cands.sort_by(|a, b| b.score.value.total_cmp(&a.score.value).then(a.feature.cmp(&b.feature)));
        for c in cands {
            if c.score.value <= threshold {
                return None;
            }
            if !early && self.tree.spec().features[c.feature].is_discrete() {
                return Some(c);
            }
            if c.score.value - self.yardstick(leaf, c.feature, permutations) > threshold {
                return Some(c);
            }
        }
        None
    }

    /// The noise yardstick of `feature` in `leaf` ([`Self::noise_score`]),
    /// computed again only once the leaf has been visited
    /// [`YARDSTICK_REFRESH`] times since it was last computed: a full leaf
    /// is evaluated after every new sample, and its yardstick moves slowly
    /// (its permutations are fixed), so recomputing it each time would
    /// multiply the cost of the search by the permutations for nothing.
    fn yardstick(&mut self, leaf: LeafId, feature: usize, permutations: u8) -> f64 {
        let now = self.tree.leaf(leaf).visits;
        let f = feature as u32;
        let cached = self.yardsticks[leaf as usize]
            .iter()
            .find(|y| y.0 == f && now.saturating_sub(y.2) < YARDSTICK_REFRESH)
            .map(|y| y.1);
        if let Some(score) = cached {
            return score;
        }
        let score = self.noise_score(leaf, feature, permutations);
        let ys = &mut self.yardsticks[leaf as usize];
        ys.retain(|y| y.0 != f);
        ys.push((f, score, now));
        score
    }

    /// The noise yardstick of `feature` in `leaf`: the best score of the
    /// feature's candidates over `permutations` copies of the values just
    /// computed, each permuted among the samples of the same action
    /// ([`permute_within_actions`], seeded by the leaf's node and the copy's
    /// number; the learner's own random stream is untouched); `f64::MIN`
    /// (finite, so that it saves) when no copy has a candidate.
    fn noise_score(&mut self, leaf: LeafId, feature: usize, permutations: u8) -> f64 {
        let node = self.tree.leaf(leaf).node as u64;
        let mut best = f64::MIN;
        let mut shuffled = std::mem::take(&mut self.shuffled);
        for p in 0..permutations {
            shuffled.clear();
            shuffled.extend_from_slice(&self.values);
            let block = &self.tree.leaf(leaf).samples;
            let seed = derive_seed(node ^ (u64::from(p) << 32), "noise yardstick");
            permute_within_actions(&mut shuffled, block.actions(), self.tree.n_actions(), seed);
            if let Some(c) = search(
                &mut self.splitter,
                &self.tree,
                &self.params.split,
                &mut self.criterion,
                leaf,
                &shuffled,
                Scope::Feature(feature),
            ) {
                best = best.max(c.score.value);
            }
        }
        self.shuffled = shuffled;
        self.stats.noise_tests += 1;
        best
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
        // The values are in the phase's value unit; the means are Q-values.
        let scale = self.unit;
        let (mut sum, mut n) = (vec![[0.0; G]; a], vec![[0usize; G]; a]);
        for (i, &v) in self.values.iter().enumerate() {
            let (act, g) = (block.action(i), group(i));
            sum[act][g] += v * scale;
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

    /// Whether `leaf` is evaluated in this processing phase: it received
    /// `reevaluate_after` samples since its last evaluation, and it holds
    /// `min_leaf_samples`, or, once its patience has run out, at least half
    /// of them.
    fn due(&self, leaf: LeafId) -> bool {
        let l = self.tree.leaf(leaf);
        let ext = &self.params.extensions;
        if l.fresh < ext.reevaluate_after {
            return false;
        }
        let n = l.samples.len();
        n >= self.params.min_leaf_samples
            || (2 * n >= self.params.min_leaf_samples
                && ext
                    .patience
                    .is_some_and(|p| self.episodes.saturating_sub(self.since[leaf as usize]) >= p))
    }

    /// The processing phase: evaluate every leaf that is due (it holds
    /// `min_leaf_samples` samples, or half as many once its patience has
    /// run out) and split it on its best candidate when that beats the
    /// threshold and, on a continuous feature, the noise yardstick. With a
    /// [`Gate`](super::Gate) the due leaves' candidates compete and at most
    /// one splits. Returns the splits made.
    pub fn process(&mut self) -> Result<usize> {
        let threshold = self.threshold();
        self.unit = self.value_unit();
        let gate = self.params.extensions.gate;
        let mut pending = std::mem::take(&mut self.dirty);
        pending.sort_unstable();
        let mut splits = 0;
        // With a gate: the due leaves whose best candidate beats the
        // threshold, with its worth.
        let mut contenders: Vec<(f64, LeafId)> = Vec::new();
        for &leaf in &pending {
            self.queued[leaf as usize] = false;
            // A leaf below min_leaf_samples or with too few fresh samples
            // keeps its count and is queued again by its next sample.
            if !self.due(leaf) {
                continue;
            }
            self.tree.mark_evaluated(leaf);
            self.since[leaf as usize] = self.episodes;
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
            let Some(c) = self.chosen_candidate(leaf, threshold) else {
                continue;
            };
            if gate.is_some() {
                contenders.push((self.worth(leaf, &c, threshold), leaf));
            } else {
                self.apply_split(leaf, &c)?;
                splits += 1;
            }
        }
        if let Some(gate) = gate {
            splits += self.gated_split(gate, threshold, contenders)?;
        }
        self.stats.splits += splits as u64;
        Ok(splits)
    }

    /// The worth of splitting `leaf` on `c` that the gate weighs: the
    /// leaf's share of the steps times the score, in units of the threshold.
    fn worth(&self, leaf: LeafId, c: &Candidate, threshold: f64) -> f64 {
        self.visit_share(leaf) * c.score.value / threshold.max(f64::MIN_POSITIVE)
    }

    /// The gate's part of a processing phase: the contenders `(worth,
    /// leaf)`, best first, are checked until one splits: with
    /// [`Gate::holdout`](super::Gate::holdout), on its honest candidate
    /// ([`Self::honest_candidate`]), whose worth must still beat the bar.
    /// A split resets the bar; a phase without one decays it. Returns the
    /// splits made (0 or 1).
    fn gated_split(&mut self, gate: super::Gate, threshold: f64, mut contenders: Vec<(f64, LeafId)>) -> Result<usize> {
        contenders.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
        for (worth, leaf) in contenders {
            if worth <= self.bar {
                break;
            }
            // The values in `self.values` are the last leaf's evaluated.
            self.revalue(leaf);
            let c = if gate.holdout {
                self.honest_candidate(leaf, threshold)
            } else {
                self.chosen_candidate(leaf, threshold)
            };
            if let Some(c) = c.filter(|c| self.worth(leaf, c, threshold) > self.bar) {
                self.apply_split(leaf, &c)?;
                self.bar = gate.reset;
                return Ok(1);
            }
        }
        self.bar *= gate.decay;
        Ok(0)
    }

    /// The share of the steps taken from `leaf` (its visits over every
    /// leaf's; 1 before any step).
    fn visit_share(&self, leaf: LeafId) -> f64 {
        let total: u64 = self.tree.leaves().iter().map(|l| l.visits).sum();
        if total == 0 {
            1.0
        } else {
            self.tree.leaf(leaf).visits as f64 / total as f64
        }
    }

    /// The candidate of `leaf` chosen on half its samples, with its score on
    /// the other half ([`Splitter::honest_split`]), when that score is
    /// still above the threshold.
    fn honest_candidate(&mut self, leaf: LeafId, threshold: f64) -> Option<Candidate> {
        self.stats.evaluations += 1;
        let block = &self.tree.leaf(leaf).samples;
        let (spec, coder) = (self.tree.spec(), self.tree.coder());
        let h = self.splitter.honest_split(
            spec,
            coder,
            &self.params.split,
            &mut self.criterion,
            block,
            &self.values,
            threshold,
        )?;
        let held = h.held_out?;
        let gate = self.params.extensions.gate.unwrap_or_default();
        if held.value <= threshold || (gate.decisive && !h.decisive) {
            return None;
        }
        if gate.permutations > 0 {
            let node = u64::from(self.tree.leaf(leaf).node);
            let null = self.splitter.held_out_null(
                coder,
                &self.params.split,
                &mut self.criterion,
                block,
                &self.values,
                &h.candidate,
                gate.permutations as usize,
                |p| derive_seed(node ^ ((p as u64) << 32), "held-out null"),
            );
            if held.value <= null.mean + gate.z * null.sd {
                return None;
            }
        }
        Some(Candidate {
            score: held,
            ..h.candidate
        })
    }

    /// Split `leaf` on `c` (its values just computed): the children's
    /// Q-values as [`ChildQ`] says, their queues and patience.
    fn apply_split(&mut self, leaf: LeafId, c: &Candidate) -> Result<()> {
        let means = (self.params.extensions.child_q == ChildQ::SampleMean).then(|| self.side_means(leaf, c));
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
        self.since.push(self.episodes);
        self.yardsticks[leaf as usize].clear();
        self.yardsticks.push(Vec::new());
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::permute_within_actions;
    use proptest::prelude::*;

    proptest! {
        /// A permutation within actions keeps each action's values (as a
        /// multiset) and depends only on the seed and the slots.
        #[test]
        fn permutations_keep_every_actions_values(
            pairs in proptest::collection::vec((0u16..3, -5.0f64..5.0), 0..60),
            seed in any::<u64>(),
        ) {
            let actions: Vec<u16> = pairs.iter().map(|p| p.0).collect();
            let values: Vec<f64> = pairs.iter().map(|p| p.1).collect();
            let mut a = values.clone();
            permute_within_actions(&mut a, &actions, 3, seed);
            let mut b = values.clone();
            permute_within_actions(&mut b, &actions, 3, seed);
            prop_assert_eq!(&a, &b);
            for act in 0..3u16 {
                let sorted = |v: &[f64]| {
                    let mut s: Vec<f64> = v.iter().zip(&actions).filter(|p| *p.1 == act).map(|p| *p.0).collect();
                    s.sort_by(f64::total_cmp);
                    s
                };
                prop_assert_eq!(sorted(&values), sorted(&a));
            }
        }
    }

    #[test]
    fn permutations_move_values_and_differ_between_seeds() {
        let actions = vec![0u16; 50];
        let values: Vec<f64> = (0..50).map(f64::from).collect();
        let mut a = values.clone();
        permute_within_actions(&mut a, &actions, 1, 1);
        let mut b = values.clone();
        permute_within_actions(&mut b, &actions, 1, 2);
        assert_ne!(a, values);
        assert_ne!(a, b);
    }
}
