//! Q-values/samples -> criterion -> split: the U-Tree learner. SARSA on the
//! tree's abstract states during episodes (sampling phase), and after every
//! episode a processing phase that re-values the samples of the leaves that
//! changed and splits those whose best candidate beats the threshold.

use crate::config::{check_td, Checked};
use crate::criterion::Criterion;
use crate::env::{EnvSpec, Status, Step};
use crate::error::{Error, Result};
use crate::policy::{argmax, EpsilonSchedule, Explorer};
use crate::rng::{splitmix64, Rng};
use crate::sarsa::Discretizer;
use crate::segment::{td_target, Segment};
use crate::split::{Candidate, SplitParams, Splitter};
use crate::store::SampleStore;
use crate::trace::{check_lambda, Traces};
use crate::train::Agent;
use crate::tree::{ChildQ, LeafId, Tree, TreeStats};
use serde::{Deserialize, Serialize};

/// U-Tree hyper-parameters.
///
/// Defaults (paper section 5 and the criteria spec): `alpha = 0.1`,
/// `gamma = 0.95`, epsilon 0.2 decaying by 0.99999 per episode,
/// `capacity = 360` samples per leaf, `min_leaf_samples = 240`,
/// `min_side = 3`, `threshold = 0.01` (SANDS' tuned value; set it per
/// criterion), children copy the parent's Q, a processing phase after every
/// episode that re-evaluates every leaf with a new sample
/// (`reevaluate_after = 1`), no cap on thresholds or leaves, one-step SARSA
/// (`lambda = 0`), no permutation gate (`null_permutations = 0`), one leaf
/// to start with (`initial_bins = 0`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct UTreeParams {
    /// Learning rate, in `(0, 1]`.
    pub alpha: f64,
    /// Discount, in `[0, 1)`.
    pub gamma: f64,
    /// Exploration schedule.
    pub epsilon: EpsilonSchedule,
    /// Samples per leaf `k` (the unbiased store keeps `k / |A|` per action).
    pub capacity: usize,
    /// A leaf is evaluated only when it holds at least this many samples.
    pub min_leaf_samples: usize,
    /// Split when the best candidate's score is strictly above this.
    pub threshold: f64,
    /// Splitter settings (`min_side`, threshold cap).
    pub split: SplitParams,
    /// Q-values of new children.
    pub child_q: ChildQ,
    /// Run the processing phase every this many episodes.
    pub process_every: usize,
    /// Stop splitting at this many leaves (`None`: no limit).
    pub max_leaves: Option<usize>,
    /// Trace decay of SARSA(lambda) on the leaves, in `[0, 1]`; 0 (the
    /// default) is the paper's one-step SARSA. **Not in the paper**: see
    /// [`crate::trace`].
    #[serde(default)]
    pub lambda: f64,
    /// Re-evaluation policy: a leaf is evaluated once it holds at least
    /// `min_leaf_samples` and has received at least this many samples since
    /// its last evaluation. 1 (the **default**) is the spec's rule: every
    /// processing phase after a new sample. Larger values skip evaluations
    /// of full leaves that gained only a few samples (**not in the paper**).
    #[serde(default = "one")]
    pub reevaluate_after: u32,
    /// Steps per sample: with `k > 1` a sample holds the discounted return
    /// of the next `k` steps and bootstraps with `gamma^k` from the
    /// observation after them (shorter at the end of an episode). 1 (the
    /// **default**) is the paper's one-step sample of eq. 1. The SARSA
    /// update of the Q-values stays one-step. **Not in the paper**: for
    /// tasks whose control step is short against the size of a leaf, where
    /// most one-step transitions stay in their leaf.
    #[serde(default = "one_u8")]
    pub sample_steps: u8,
    /// Q-values of the first leaf (**default** 0, the paper's). With a step
    /// cost, 0 is optimistic and the greedy policy keeps trying the least
    /// tried action; `-cost / (1 - gamma)`, the value of never reaching a
    /// goal, is pessimistic and lets the first goals stand out. **Not in
    /// the paper.**
    #[serde(default)]
    pub q_init: f64,
    /// SMDP updates on the leaves (**default** off, the paper's one-step
    /// updates): a Q-value is updated once per run of steps in the same leaf
    /// with the same action, towards the run's discounted return plus the
    /// discounted value of the leaf and action that follow; and a sample
    /// whose next observation is in its own leaf is valued with its own
    /// action's Q instead of the max (`hold` of [`Tree::sample_values`]).
    /// **Not in the paper**: see [`crate::segment`].
    #[serde(default)]
    pub smdp: bool,
    /// Store a sample every this many control steps of an episode (its
    /// first step, then every `sample_stride`-th). 1 (the **default**, the
    /// paper's) stores every step. **Not in the paper**: consecutive steps
    /// of a continuous task are nearly the same sample, so a leaf filled by
    /// every step holds the passes of a few episodes only; a stride spreads
    /// its samples over more passes. The SARSA update still runs every step.
    #[serde(default = "one")]
    pub sample_stride: u32,
    /// Sample-based value iteration (**default** off, the paper's SARSA
    /// values): in every processing phase, each leaf that received samples
    /// takes as `Q(leaf, a)` the mean of `V(T)` (eq. 1) over its samples of
    /// action `a` (actions with fewer than `min_side` samples keep theirs).
    /// McCallum's U-Tree computes its Q-values from its instances in this
    /// way; SARSA still updates the leaves during episodes. **Not in the
    /// paper.**
    #[serde(default)]
    pub model_q: bool,
    /// Permutation gate on splits (**default** 0, off: the paper's
    /// threshold test alone). With `k > 0`, a leaf whose best candidate
    /// beats the threshold is split only if that score is also strictly
    /// above the best candidate's score on each of `k` copies of the
    /// leaf's samples whose values `V(T)` are shuffled among the samples of
    /// the same action. The best of many candidates is biased upward even
    /// when no feature matters; the shuffled copies measure that bias on
    /// the leaf's own data, so a split passes a test at level
    /// `1 / (k + 1)` (e.g. `k = 19`: 5%) that its feature and threshold
    /// separate values, corrected for the number of candidates tried.
    /// Costs `k` further split searches per candidate that beats the
    /// threshold. The test covers one evaluation: a leaf re-evaluated after
    /// every new sample (`reevaluate_after = 1`) gets a new chance each
    /// time, so the gate delays splits more than it prevents them unless
    /// `reevaluate_after` spaces the evaluations out. **Not in the paper.**
    #[serde(default)]
    pub null_permutations: u32,
    /// The tree's first partition (**default** 0: one leaf, the paper's).
    /// With `b > 0` the tree starts as the flat table's grid: every
    /// continuous feature cut into `b` equal bins over its declared bounds,
    /// every discrete feature into one cell per value (the partition of
    /// [`crate::sarsa::Discretizer`] with `b` bins), and the criterion
    /// refines it where the samples say a distinction matters. The grid's
    /// splits are made before any sample, with score 0; they are counted in
    /// [`UTree::grid_splits`]. **Not in the paper.**
    #[serde(default)]
    pub initial_bins: usize,
}

fn one_u8() -> u8 {
    1
}

fn one() -> u32 {
    1
}

impl Default for UTreeParams {
    fn default() -> Self {
        UTreeParams {
            alpha: 0.1,
            gamma: 0.95,
            epsilon: EpsilonSchedule::default(),
            capacity: 360,
            min_leaf_samples: 240,
            threshold: 0.01,
            split: SplitParams::default(),
            child_q: ChildQ::CopyParent,
            process_every: 1,
            max_leaves: None,
            lambda: 0.0,
            reevaluate_after: 1,
            sample_steps: 1,
            q_init: 0.0,
            smdp: false,
            sample_stride: 1,
            model_q: false,
            null_permutations: 0,
            initial_bins: 0,
        }
    }
}

impl UTreeParams {
    /// Defaults (see the type's doc).
    pub fn new() -> Self {
        Self::default()
    }
    /// Set the split threshold.
    pub fn threshold(mut self, t: f64) -> Self {
        self.threshold = t;
        self
    }
    /// Set the learning rate.
    pub fn alpha(mut self, a: f64) -> Self {
        self.alpha = a;
        self
    }
    /// Set the discount.
    pub fn gamma(mut self, g: f64) -> Self {
        self.gamma = g;
        self
    }
    /// Set the exploration schedule.
    pub fn epsilon(mut self, e: EpsilonSchedule) -> Self {
        self.epsilon = e;
        self
    }
    /// Set the leaf capacity.
    pub fn capacity(mut self, k: usize) -> Self {
        self.capacity = k;
        self
    }
    /// Set the minimum samples for a leaf evaluation.
    pub fn min_leaf_samples(mut self, n: usize) -> Self {
        self.min_leaf_samples = n;
        self
    }
    /// Set the permutation gate's shuffle count (0 = off, the paper's).
    pub fn null_permutations(mut self, k: u32) -> Self {
        self.null_permutations = k;
        self
    }
    /// Start the tree from the flat table's grid of `b` bins per continuous
    /// feature (0: one leaf).
    pub fn initial_bins(mut self, b: usize) -> Self {
        self.initial_bins = b;
        self
    }
    /// Set `min_side`.
    pub fn min_side(mut self, n: usize) -> Self {
        self.split.min_side = n;
        self
    }
    /// Cap the thresholds scored per feature.
    pub fn max_thresholds(mut self, n: Option<usize>) -> Self {
        self.split.max_thresholds = n;
        self
    }
    /// Set how children start their Q-values.
    pub fn child_q(mut self, c: ChildQ) -> Self {
        self.child_q = c;
        self
    }
    /// Cap the number of leaves.
    pub fn max_leaves(mut self, n: Option<usize>) -> Self {
        self.max_leaves = n;
        self
    }
    /// Set the trace decay (0 = one-step SARSA, the paper's).
    pub fn lambda(mut self, lambda: f64) -> Self {
        self.lambda = lambda;
        self
    }
    /// Set the re-evaluation policy (new samples between two evaluations of
    /// a leaf; 1 = the spec's rule).
    pub fn reevaluate_after(mut self, n: u32) -> Self {
        self.reevaluate_after = n;
        self
    }
    /// Set the initial Q-values (0 = the paper's).
    pub fn q_init(mut self, q: f64) -> Self {
        self.q_init = q;
        self
    }
    /// Set the steps per sample (1 = the paper's one-step samples).
    pub fn sample_steps(mut self, k: u8) -> Self {
        self.sample_steps = k;
        self
    }
    /// Set the control steps between two stored samples (1 = every step,
    /// the paper's).
    pub fn sample_stride(mut self, n: u32) -> Self {
        self.sample_stride = n;
        self
    }
    /// Turn sample-based value iteration on or off (off = the paper's).
    pub fn model_q(mut self, on: bool) -> Self {
        self.model_q = on;
        self
    }
    /// Turn SMDP updates on the leaves on or off (off = the paper's).
    pub fn smdp(mut self, on: bool) -> Self {
        self.smdp = on;
        self
    }
    /// Validate.
    pub fn check(self) -> Result<Checked<Self>> {
        check_td(self.alpha, self.gamma)?;
        check_lambda(self.lambda)?;
        self.epsilon.validate()?;
        if !(2..=u16::MAX as usize).contains(&self.capacity) {
            return Err(Error::param(
                "capacity",
                self.capacity,
                "a leaf holds between 2 and 65535 samples (paper: 360)",
            ));
        }
        if self.min_leaf_samples > self.capacity {
            return Err(Error::param(
                "min_leaf_samples",
                self.min_leaf_samples,
                format!(
                    "cannot exceed the leaf capacity {} (a leaf would never be evaluated)",
                    self.capacity
                ),
            ));
        }
        if !self.threshold.is_finite() {
            return Err(Error::param(
                "threshold",
                self.threshold,
                "the split threshold must be a finite number",
            ));
        }
        if self.split.min_side == 0 {
            return Err(Error::param(
                "min_side",
                0,
                "use at least 1 sample per side (default 3)",
            ));
        }
        if self.split.max_thresholds == Some(0) {
            return Err(Error::param("max_thresholds", 0, "use None for no cap, or at least 1"));
        }
        if self.max_leaves == Some(0) {
            return Err(Error::param(
                "max_leaves",
                0,
                "a tree has at least 1 leaf: use None for no limit, or at least 1 (1 = never split)",
            ));
        }
        if !self.q_init.is_finite() {
            return Err(Error::param(
                "q_init",
                self.q_init,
                "the initial Q-value must be a finite number",
            ));
        }
        if self.sample_steps == 0 {
            return Err(Error::param(
                "sample_steps",
                0,
                "a sample spans at least 1 step (default 1: the paper's eq. 1)",
            ));
        }
        if self.reevaluate_after == 0 {
            return Err(Error::param(
                "reevaluate_after",
                0,
                "a leaf needs at least 1 new sample to be re-evaluated (default 1)",
            ));
        }
        if self.sample_stride == 0 {
            return Err(Error::param(
                "sample_stride",
                0,
                "store a sample at least every 1 step (default 1: every step)",
            ));
        }
        if self.process_every == 0 {
            return Err(Error::param(
                "process_every",
                0,
                "run the processing phase at least every episode count >= 1",
            ));
        }
        Ok(Checked(self))
    }
}

/// Counters of the processing phases.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct ProcessStats {
    /// Leaf evaluations (split searches).
    pub evaluations: u64,
    /// Splits made.
    pub splits: u64,
    /// Samples re-valued.
    pub values: u64,
    /// Split searches on shuffled values (`null_permutations`).
    #[serde(default)]
    pub null_searches: u64,
    /// Candidates that beat the threshold but not their shuffled copies
    /// (`null_permutations`), so were not split.
    #[serde(default)]
    pub null_rejections: u64,
}

/// A U-Tree learner, generic over its split criterion `C` and sample store `S`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct UTree<C, S> {
    params: Checked<UTreeParams>,
    criterion: C,
    tree: Tree<S>,
    eps: f64,
    episodes: u64,
    cur_leaf: LeafId,
    /// Leaves that received samples since the last processing phase.
    dirty: Vec<LeafId>,
    /// Whether a leaf is in `dirty`.
    queued: Vec<bool>,
    stats: ProcessStats,
    #[serde(skip)]
    splitter: Splitter,
    #[serde(skip)]
    values: Vec<f64>,
    /// Shuffled values and per-action slot lists (`null_permutations`).
    #[serde(skip)]
    null: NullScratch,
    #[serde(skip)]
    traces: Traces,
    #[serde(skip)]
    explorer: Explorer,
    /// Steps of the current episode not yet stored (`sample_steps > 1`).
    #[serde(skip)]
    pending: std::collections::VecDeque<Pending>,
    /// The current run of steps in one leaf with one action (`smdp`).
    #[serde(skip)]
    segment: Segment,
    /// Control steps of the current episode so far (`sample_stride`).
    #[serde(skip)]
    step: u32,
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
fn seed_grid<S: SampleStore>(tree: &mut Tree<S>, spec: &EnvSpec, bins: usize) -> Result<()> {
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

/// Scratch space of the permutation gate.
#[derive(Debug, Clone, Default)]
struct NullScratch {
    values: Vec<f64>,
    /// Sample slots per action.
    slots: Vec<Vec<u32>>,
}

/// A step waiting for the rest of its multi-step sample.
#[derive(Debug, Clone)]
struct Pending {
    /// Whether this step's sample is stored (`sample_stride`).
    keep: bool,
    leaf: LeafId,
    obs: Vec<f64>,
    action: usize,
    reward: f64,
}

impl<C: Criterion, S: SampleStore> UTree<C, S> {
    /// A one-leaf U-Tree for `spec`.
    pub fn new(spec: &EnvSpec, params: Checked<UTreeParams>, criterion: C) -> Result<Self> {
        let mut tree = Tree::new(spec, params.capacity)?;
        if params.q_init != 0.0 {
            tree.set_q_row(0, &vec![params.q_init; spec.n_actions()]);
        }
        if S::NAME == "unbiased" && params.capacity < spec.n_actions() {
            return Err(Error::param(
                "capacity",
                params.capacity,
                format!(
                    "the unbiased store needs at least one sample per action ({} actions)",
                    spec.n_actions()
                ),
            ));
        }
        seed_grid(&mut tree, spec, params.initial_bins)?;
        let queued = vec![false; tree.n_leaves()];
        Ok(UTree {
            eps: params.epsilon.start,
            params,
            criterion,
            tree,
            episodes: 0,
            cur_leaf: 0,
            dirty: Vec::new(),
            queued,
            stats: ProcessStats::default(),
            splitter: Splitter::new(),
            values: Vec::new(),
            null: NullScratch::default(),
            traces: Traces::default(),
            explorer: Explorer::default(),
            pending: Default::default(),
            segment: Segment::default(),
            step: 0,
        })
    }

    /// Store a sample in `leaf` and queue the leaf for the processing phase.
    #[allow(clippy::too_many_arguments)]
    #[inline]
    fn store(
        &mut self,
        leaf: LeafId,
        obs: &[f64],
        action: usize,
        ret: f64,
        next_obs: &[f64],
        steps: u8,
        next_node: u32,
        rng: &mut Rng,
    ) {
        if !self.queued[leaf as usize] {
            self.queued[leaf as usize] = true;
            self.dirty.push(leaf);
        }
        self.tree
            .add_sample_steps(leaf, obs, action, ret, next_obs, steps, next_node, rng);
    }

    /// Multi-step samples: queue this step and store the samples it
    /// completes (all pending ones when the episode ends).
    #[allow(clippy::too_many_arguments)]
    fn store_multi_step(
        &mut self,
        leaf: LeafId,
        obs: &[f64],
        action: usize,
        step: Step,
        next_obs: &[f64],
        next_node: u32,
        rng: &mut Rng,
    ) {
        let keep = self.stores_this_step();
        self.pending.push_back(Pending {
            keep,
            leaf,
            obs: obs.to_vec(),
            action,
            reward: step.reward,
        });
        let ended = step.status != Status::Running;
        let terminal = step.status == Status::Terminated;
        let n = self.params.sample_steps as usize;
        let gamma = self.params.gamma;
        while self.pending.len() == n || (ended && !self.pending.is_empty()) {
            let ret = self.pending.iter().rev().fold(0.0, |acc, p| p.reward + gamma * acc);
            let k = if terminal { 0 } else { self.pending.len() as u8 };
            let p = self.pending.pop_front().expect("not empty");
            if p.keep {
                self.store(p.leaf, &p.obs, p.action, ret, next_obs, k, next_node, rng);
            }
            if !ended {
                break;
            }
        }
    }

    /// Whether this step's sample is stored (`sample_stride`; no division
    /// on the default stride 1, the hot path).
    #[inline]
    fn stores_this_step(&self) -> bool {
        let n = self.params.sample_stride;
        n == 1 || self.step % n == 0
    }

    /// The tree.
    pub fn tree(&self) -> &Tree<S> {
        &self.tree
    }
    /// The parameters.
    pub fn params(&self) -> &UTreeParams {
        &self.params
    }
    /// The criterion.
    pub fn criterion(&self) -> &C {
        &self.criterion
    }
    /// Size figures of the tree.
    pub fn stats(&self) -> TreeStats {
        self.tree.stats()
    }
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
        (self.params.initial_bins > 0)
            .then(|| grid(self.tree.spec(), self.params.initial_bins))
            .flatten()
    }
    /// Processing-phase counters.
    pub fn process_stats(&self) -> ProcessStats {
        self.stats
    }
    /// Episodes completed.
    pub fn episodes(&self) -> u64 {
        self.episodes
    }

    /// Evaluate one leaf now: re-value its samples and find its best
    /// candidate (no split is made).
    pub fn evaluate_leaf(&mut self, leaf: LeafId) -> Option<Candidate> {
        self.revalue(leaf);
        self.best_candidate(leaf)
    }

    /// `V(T)` of every sample of `leaf`, into `self.values`.
    fn revalue(&mut self, leaf: LeafId) {
        self.tree
            .sample_values(leaf, self.params.gamma, self.params.smdp, &mut self.values);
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

    /// The permutation gate (`null_permutations`): whether `score`, the
    /// best candidate's on the values just computed, is strictly above the
    /// best candidate's on each of `k` within-action shuffles of them. The
    /// shuffles are drawn from a hash of the episode count and the leaf, so
    /// a run stays reproducible without touching the agent's generator.
    fn beats_its_null(&mut self, leaf: LeafId, score: f64) -> bool {
        let k = self.params.null_permutations;
        if k == 0 {
            return true;
        }
        let block = &self.tree.leaf(leaf).samples;
        let NullScratch { values, slots } = &mut self.null;
        slots.resize_with(self.tree.n_actions(), Vec::new);
        slots.iter_mut().for_each(Vec::clear);
        for i in 0..block.len() {
            slots[block.action(i)].push(i as u32);
        }
        let mut state = splitmix64(self.episodes ^ (u64::from(leaf) << 40));
        let mut draw = |n: usize| {
            state = splitmix64(state);
            ((u128::from(state) * n as u128) >> 64) as usize
        };
        values.clone_from(&self.values);
        for _ in 0..k {
            // Fisher-Yates within each action's slots.
            for s in slots.iter() {
                for j in (1..s.len()).rev() {
                    let o = draw(j + 1);
                    values.swap(s[j] as usize, s[o] as usize);
                }
            }
            let null = search(
                &mut self.splitter,
                &self.tree,
                &self.params.split,
                &mut self.criterion,
                leaf,
                values,
            );
            self.stats.null_searches += 1;
            if null.is_some_and(|n| n.score.value >= score) {
                self.stats.null_rejections += 1;
                return false;
            }
        }
        true
    }

    /// `model_q`: set `Q(leaf, a)` to the mean of the values just computed
    /// over the samples of `a` (actions below `min_side` samples keep theirs).
    fn set_sample_means(&mut self, leaf: LeafId) {
        let [means] = self.action_means(leaf, |_| 0);
        self.set_row_from_means(leaf, &means);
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
        let mut pending = std::mem::take(&mut self.dirty);
        pending.sort_unstable();
        let mut splits = 0;
        for &leaf in &pending {
            self.queued[leaf as usize] = false;
            // A leaf below min_leaf_samples or with too few fresh samples
            // keeps its count and is queued again by its next sample.
            let l = self.tree.leaf(leaf);
            let due = l.fresh >= self.params.reevaluate_after && l.samples.len() >= self.params.min_leaf_samples;
            if self.params.model_q {
                self.revalue(leaf);
                self.set_sample_means(leaf);
            }
            if !due {
                continue;
            }
            self.tree.mark_evaluated(leaf);
            // A full tree is not evaluated: no candidate could be split.
            if self.params.max_leaves.is_some_and(|m| self.tree.n_leaves() >= m) {
                continue;
            }
            if !self.params.model_q {
                self.revalue(leaf);
            }
            if let Some(c) = self.best_candidate(leaf) {
                if c.score.value > self.params.threshold && self.beats_its_null(leaf, c.score.value) {
                    let means = (self.params.child_q == ChildQ::SampleMean).then(|| self.side_means(leaf, &c));
                    let (l, r) = self
                        .tree
                        .split(leaf, c.feature, c.threshold, c.score.value, self.params.child_q)?;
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

    /// Save as JSON (with a format version).
    pub fn to_json(&self) -> Result<String>
    where
        C: Serialize,
    {
        serde_json::to_string(&Saved {
            format: FORMAT,
            model: self,
        })
        .map_err(|e| Error::Load(e.to_string()))
    }

    /// Load from [`UTree::to_json`]'s output.
    pub fn from_json(s: &str) -> Result<Self>
    where
        C: for<'de> Deserialize<'de>,
    {
        let v: Saved<Self> = serde_json::from_str(s).map_err(|e| Error::Load(format!("not a saved U-Tree: {e}")))?;
        if v.format != FORMAT {
            return Err(Error::Load(format!(
                "saved with format {} but this utree reads format {FORMAT}; re-save it with a matching utree version",
                v.format
            )));
        }
        let mut m = v.model;
        m.params = m.params.into_inner().check()?;
        m.tree
            .check_invariants()
            .map_err(|e| Error::Load(format!("corrupt tree: {e}")))?;
        Ok(m)
    }
}

/// Version of the saved layout (3: compact sample blocks; 4: fresh-sample
/// counts per leaf; 5: no per-leaf code histograms, the splitter counts).
const FORMAT: u32 = 5;

#[derive(Serialize, Deserialize)]
struct Saved<T> {
    format: u32,
    model: T,
}

impl<C: Criterion, S: SampleStore> Agent for UTree<C, S> {
    fn begin_episode(&mut self, obs: &[f64], rng: &mut Rng) -> usize {
        self.traces.clear();
        self.pending.clear();
        self.segment = Segment::default();
        self.step = 0;
        self.cur_leaf = self.tree.lookup(obs);
        self.explorer.reset();
        let a = self
            .explorer
            .act(self.tree.q(self.cur_leaf), self.eps, &self.params.epsilon, rng);
        self.tree.prefetch_leaf(self.cur_leaf);
        a
    }

    fn observe(&mut self, obs: &[f64], action: usize, step: Step, next_obs: &[f64], rng: &mut Rng) -> usize {
        let leaf = self.cur_leaf;
        // The sample goes to `leaf`, whose record was hinted when `action`
        // was chosen; hint its store now, so that the misses overlap the
        // lookup of the next leaf.
        self.tree.prefetch_sample(leaf, action);
        let terminal = step.status == Status::Terminated;
        let (next_q, next_node, next_leaf, next_action) = if terminal {
            (0.0, 0, leaf, 0)
        } else {
            let node = self.tree.descend(0, next_obs);
            let nl = self.tree.leaf_of_node(node);
            let na = self.explorer.act(self.tree.q(nl), self.eps, &self.params.epsilon, rng);
            self.cur_leaf = nl;
            self.tree.prefetch_leaf(nl);
            (self.tree.q(nl)[na], node, nl, na)
        };
        if self.params.sample_steps > 1 {
            self.store_multi_step(leaf, obs, action, step, next_obs, next_node, rng);
        } else if self.stores_this_step() {
            let steps = if terminal { 0 } else { 1 };
            self.store(leaf, obs, action, step.reward, next_obs, steps, next_node, rng);
        }
        self.step = self.step.wrapping_add(1);
        let goes_on = step.status == Status::Running && next_leaf == leaf && next_action == action;
        let segment = self.params.smdp.then_some(&mut self.segment);
        let Some((target, discount)) = td_target(segment, step.reward, self.params.gamma, next_q, goes_on) else {
            return next_action;
        };
        let alpha = self.params.alpha;
        let q = self.tree.q(leaf)[action];
        if self.params.lambda > 0.0 {
            self.traces.visit(leaf, action);
            let tree = &mut self.tree;
            let decay = discount * self.params.lambda;
            self.traces.apply(alpha * (target - q), decay, |l, a, d| {
                let q = tree.q(l)[a];
                tree.set_q(l, a, q + d);
            });
        } else {
            self.tree.set_q(leaf, action, q + alpha * (target - q));
        }
        next_action
    }

    fn end_episode(&mut self, _rng: &mut Rng) -> Result<()> {
        // Leaf ids of traced pairs would not survive a split; steps still
        // pending (an episode cut short without a final status) have no
        // next observation to bootstrap from.
        self.traces.clear();
        self.pending.clear();
        self.episodes += 1;
        self.eps = self.params.epsilon.next(self.eps);
        if self.episodes % self.params.process_every as u64 == 0 {
            self.process()?;
        }
        Ok(())
    }

    fn greedy_action(&self, obs: &[f64]) -> usize {
        argmax(self.tree.q(self.tree.lookup(obs)))
    }

    fn size(&self) -> usize {
        self.tree.n_leaves()
    }

    fn epsilon(&self) -> f64 {
        self.eps
    }
}
