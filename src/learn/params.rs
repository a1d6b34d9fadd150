//! U-Tree hyper-parameters: the paper's knobs, and the [`Extensions`]
//! beyond the paper (each off, or at the paper's value, by default).

use super::explore::EpsilonSchedule;
use super::novelty::Novelty;
use super::td::{check_lambda, check_td};
use crate::checked::Checked;
use crate::error::{Error, Result};
use crate::split::SplitParams;
use crate::tree::ChildQ;
use serde::{Deserialize, Serialize};

/// U-Tree hyper-parameters.
///
/// Defaults (paper, section 5, and docs/rules/utree.md): `alpha = 0.1`,
/// `gamma = 0.95`, epsilon 0.2 decaying by 0.99999 per episode,
/// `capacity = 360` samples per leaf, `min_leaf_samples = 240`,
/// `min_side = 3`, the criterion's own threshold
/// ([`Criterion::default_threshold`](crate::split::Criterion::default_threshold)),
/// a processing phase after every episode, no cap on thresholds, and the
/// [`Extensions`] at the paper's values but one: the patience of slowly
/// filling leaves ([`UTreeParams::paper`] turns it off). These are the defaults of the
/// paper's 100,000-episode runs; [`UTreeParams::for_budget`] fits the
/// exploration and the patience to another budget.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct UTreeParams {
    /// Learning rate, in `(0, 1]`.
    pub alpha: f64,
    /// Discount, in `[0, 1]`; 1 (no discount) needs episodes that end, by
    /// a terminal state or a time limit ([`TimeLimit`](crate::env::TimeLimit)).
    pub gamma: f64,
    /// Exploration schedule.
    pub epsilon: EpsilonSchedule,
    /// Samples per leaf `k` (the unbiased store keeps `k / |A|` per action).
    pub capacity: usize,
    /// A leaf is evaluated only when it holds at least this many samples.
    pub min_leaf_samples: usize,
    /// Split when the best candidate's score is strictly above this.
    /// `None` (**default**): the criterion's own default threshold.
    #[serde(default)]
    pub threshold: Option<f64>,
    /// Splitter settings (`min_side`, threshold cap).
    pub split: SplitParams,
    /// Run the processing phase every this many episodes.
    pub process_every: usize,
    /// Extensions beyond the paper (serialised inline, beside the fields
    /// above, so that configurations saved before the grouping still load).
    #[serde(flatten)]
    pub extensions: Extensions,
}

/// The extensions of U-Tree beyond the paper, each off (or at the paper's
/// value) by default; docs/rules/utree.md says what each changes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Extensions {
    /// The tree's first partition (**default** 0: one leaf, the paper's).
    /// With `b > 0` the tree starts as the flat table's grid: every
    /// continuous feature cut into `b` equal bins over its declared bounds,
    /// every discrete feature into one cell per value (the partition of
    /// [`Discretizer`](super::Discretizer) with `b` bins), and the criterion
    /// refines it where the samples say a distinction matters. The grid's
    /// splits are made before any sample, with score 0; they are counted in
    /// [`UTree::grid_splits`](super::UTree::grid_splits).
    #[serde(default)]
    pub initial_bins: usize,
    /// Steps per sample: with `k > 1` a sample holds the discounted return
    /// of the next `k` steps and bootstraps with `gamma^k` from the
    /// observation after them (shorter at the end of an episode). 1 (the
    /// **default**) is the paper's one-step sample of eq. 1. The SARSA
    /// update of the Q-values stays one-step. For tasks whose control step
    /// is short against the size of a leaf, where most one-step transitions
    /// stay in their leaf.
    #[serde(default = "one_u8")]
    pub sample_steps: u8,
    /// Re-evaluation policy: a leaf is evaluated once it holds at least
    /// `min_leaf_samples` and has received at least this many samples since
    /// its last evaluation. 1 (the **default**) is the paper's rule: every
    /// processing phase after a new sample. Larger values skip evaluations
    /// of full leaves that gained only a few samples.
    #[serde(default = "one")]
    pub reevaluate_after: u32,
    /// Q-values of new children (**default** [`ChildQ::CopyParent`], the
    /// paper's).
    #[serde(default)]
    pub child_q: ChildQ,
    /// Trace decay of SARSA(lambda) on the leaves, in `[0, 1]`; 0 (the
    /// **default**) is the paper's one-step SARSA (see [`Traces`](super::Traces)).
    #[serde(default)]
    pub lambda: f64,
    /// Stop splitting at this many leaves (**default** `None`: no limit,
    /// the paper's).
    #[serde(default)]
    pub max_leaves: Option<usize>,
    /// Patience of a leaf that fills slowly, in episodes: a leaf holding
    /// fewer than `min_leaf_samples` samples (but at least `2 * min_side`)
    /// is evaluated on what it holds once this many episodes have passed
    /// since it was made or last evaluated. A leaf the greedy policy avoids
    /// gets samples only from exploration; without patience it may never
    /// fill, never split, and keep the wrong values that make the policy
    /// avoid it. `None`: wait for `min_leaf_samples` (the paper's rule).
    /// **Default** a quarter of the budget ([`UTreeParams::for_budget`]):
    /// `Some(25000)` for the paper's 100,000 episodes (docs/rules/utree.md;
    /// not in the paper).
    #[serde(default)]
    pub patience: Option<u64>,
    /// The noise yardstick of a split on a continuous feature: the winning
    /// candidate must score above the best score of the same feature on
    /// each of this many copies of the leaf's samples whose values were
    /// shuffled among the samples of the same action (which keeps every
    /// action's mean and destroys any link to the feature). 0 (the
    /// **default**, the paper's rule): no yardstick. Not in the paper; it
    /// measured no help on the classic suite and the physics football
    /// (docs/extensions.md). Discrete features are tested only in leaves
    /// evaluated early, by patience.
    #[serde(default)]
    pub noise_permutations: u8,
    /// When a score is enough to split ([`Gate`]). `None` (**default**, the
    /// paper's rule): a due leaf splits when its best candidate scores
    /// above the threshold.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gate: Option<Gate>,
    /// The criteria see the values in units of the larger of the reward
    /// scale and the span of the leaves' greedy values, so that a task
    /// whose values add up over a long horizon meets the same thresholds
    /// as one whose values are a single reward. `false` (**default**): the
    /// reward scale alone.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub span_unit: bool,
    /// A count bonus for reaching rarely seen states ([`Novelty`]); `None`
    /// (**default**): the task's reward alone.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub novelty: Option<Novelty>,
    /// With multi-step samples: a sample also ends as soon as the next
    /// state is in another leaf than the one it started in, so that it is a
    /// transition between abstract states (at most `sample_steps` steps).
    /// A tree of one leaf then learns from `sample_steps`-step returns,
    /// which carry a signal before any split; a fine tree from the
    /// one-step samples of eq. 1. `false` (**default**): every sample spans
    /// `sample_steps` steps.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub leaf_returns: bool,
}

/// The growth gate (not in the paper): a leaf splits only when its split
/// is worth it against the rest of the tree.
///
/// After every processing phase the due leaves' best candidates compete:
/// the one with the largest worth `P(S) s / t` (the leaf's share of the
/// steps `P(S)`, its best score `s`, the threshold `t`) splits if its worth
/// beats the bar `b`, and the bar goes back to [`Gate::reset`]; otherwise
/// the bar decays by [`Gate::decay`]. At most one split per phase. The bar
/// is the schedule of Conservative Q-Improvement (Roth et al. 2019).
/// With [`Gate::holdout`] the score `s` is an honest one
/// ([`Honest`](crate::split::Honest)): the candidate is chosen on half the
/// leaf's samples and scored on the other half, and it must still beat the
/// threshold there (docs/rules/utree.md).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Gate {
    /// The bar after a split, in units of the threshold (> 0).
    pub reset: f64,
    /// Factor applied to the bar after a phase without a split, in `(0, 1]`.
    pub decay: f64,
    /// Score candidates on samples that did not choose them.
    pub holdout: bool,
    /// With `holdout`: permutations of the held-out values that give the
    /// null spread of the held-out score (0: none).
    #[serde(default)]
    pub permutations: u8,
    /// With `permutations`: the held-out score must exceed the null mean
    /// by this many null standard deviations.
    #[serde(default)]
    pub z: f64,
    /// With `holdout`: the held-out halves of the two sides must prefer
    /// different actions (a split that changes no decision is not made).
    #[serde(default)]
    pub decisive: bool,
}

impl Default for Gate {
    fn default() -> Self {
        Gate {
            reset: 1.0,
            decay: 0.9,
            holdout: true,
            permutations: 8,
            z: 2.0,
            decisive: false,
        }
    }
}

fn one_u8() -> u8 {
    1
}

fn one() -> u32 {
    1
}

impl Default for Extensions {
    fn default() -> Self {
        Extensions {
            initial_bins: 0,
            sample_steps: 1,
            reevaluate_after: 1,
            child_q: ChildQ::CopyParent,
            lambda: 0.0,
            max_leaves: None,
            patience: Some(25_000),
            noise_permutations: 0,
            gate: None,
            span_unit: false,
            novelty: None,
            leaf_returns: false,
        }
    }
}

impl Default for UTreeParams {
    fn default() -> Self {
        UTreeParams {
            alpha: 0.1,
            gamma: 0.95,
            epsilon: EpsilonSchedule::default(),
            capacity: 360,
            min_leaf_samples: 240,
            threshold: None,
            split: SplitParams::default(),
            process_every: 1,
            extensions: Extensions::default(),
        }
    }
}

impl UTreeParams {
    /// Defaults (see the type's doc): [`UTreeParams::for_budget`] of the
    /// paper's 100,000 episodes.
    pub fn new() -> Self {
        Self::default()
    }
    /// The library's defaults for a run of `episodes` episodes: the
    /// exploration schedule of [`EpsilonSchedule::for_budget`] and a
    /// patience of a quarter of the budget (at least 1 episode); every
    /// other field at its default. `for_budget(100_000)` is the default.
    pub fn for_budget(episodes: usize) -> Self {
        UTreeParams {
            epsilon: EpsilonSchedule::for_budget(episodes),
            ..Self::default()
        }
        .patience(Some((episodes as u64 / 4).max(1)))
    }
    /// The paper's rules: the defaults without the extension that is on by
    /// default (no patience).
    pub fn paper() -> Self {
        Self::default().patience(None)
    }
    /// Set the split threshold (instead of the criterion's default).
    pub fn threshold(mut self, t: f64) -> Self {
        self.threshold = Some(t);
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
    /// Start the tree from the flat table's grid of `b` bins per continuous
    /// feature (0: one leaf; [`Extensions::initial_bins`]).
    pub fn initial_bins(mut self, b: usize) -> Self {
        self.extensions.initial_bins = b;
        self
    }
    /// Set how children start their Q-values ([`Extensions::child_q`]).
    pub fn child_q(mut self, c: ChildQ) -> Self {
        self.extensions.child_q = c;
        self
    }
    /// Cap the number of leaves ([`Extensions::max_leaves`]).
    pub fn max_leaves(mut self, n: Option<usize>) -> Self {
        self.extensions.max_leaves = n;
        self
    }
    /// Set the patience of slowly filling leaves ([`Extensions::patience`]).
    pub fn patience(mut self, episodes: Option<u64>) -> Self {
        self.extensions.patience = episodes;
        self
    }
    /// Set the permutations of the noise yardstick (0 = off;
    /// [`Extensions::noise_permutations`]).
    pub fn noise_permutations(mut self, n: u8) -> Self {
        self.extensions.noise_permutations = n;
        self
    }
    /// Set the count bonus ([`Extensions::novelty`]; `None`: off).
    pub fn novelty(mut self, novelty: Option<Novelty>) -> Self {
        self.extensions.novelty = novelty;
        self
    }
    /// Set the growth gate ([`Extensions::gate`]; `None`: the paper's rule).
    pub fn gate(mut self, gate: Option<Gate>) -> Self {
        self.extensions.gate = gate;
        self
    }
    /// Set the trace decay (0 = one-step SARSA, the paper's;
    /// [`Extensions::lambda`]).
    pub fn lambda(mut self, lambda: f64) -> Self {
        self.extensions.lambda = lambda;
        self
    }
    /// Set the re-evaluation policy (new samples between two evaluations of
    /// a leaf; 1 = the paper's rule; [`Extensions::reevaluate_after`]).
    pub fn reevaluate_after(mut self, n: u32) -> Self {
        self.extensions.reevaluate_after = n;
        self
    }
    /// Set the steps per sample (1 = the paper's one-step samples;
    /// [`Extensions::sample_steps`]).
    pub fn sample_steps(mut self, k: u8) -> Self {
        self.extensions.sample_steps = k;
        self
    }
    /// Validate (the [`Check`](crate::checked::Check) trait's check, callable
    /// without importing it).
    pub fn check(self) -> Result<Checked<Self>> {
        check_td(self.alpha, self.gamma)?;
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
        if let Some(t) = self.threshold.filter(|t| !(t.is_finite() && *t >= 0.0)) {
            return Err(Error::param(
                "threshold",
                t,
                "the split threshold must be a finite number >= 0 (or None for the criterion's default); \
                 below 0 every candidate would split",
            ));
        }
        if self.split.min_side == 0 {
            return Err(Error::param(
                "min_side",
                0,
                "use at least 1 sample per side (default 3)",
            ));
        }
        if !(0.0..0.5).contains(&self.split.min_share) {
            return Err(Error::param(
                "min_share",
                self.split.min_share,
                "the share of a leaf's samples each side must hold is in [0, 0.5) (0: only min_side)",
            ));
        }
        if self.split.max_thresholds == Some(0) {
            return Err(Error::param("max_thresholds", 0, "use None for no cap, or at least 1"));
        }
        if self.process_every == 0 {
            return Err(Error::param(
                "process_every",
                0,
                "run the processing phase at least every episode count >= 1",
            ));
        }
        self.extensions.check()?;
        Ok(Checked(self))
    }
}

impl Extensions {
    /// Check the ranges.
    fn check(&self) -> Result<()> {
        check_lambda(self.lambda)?;
        if self.max_leaves == Some(0) {
            return Err(Error::param(
                "max_leaves",
                0,
                "a tree has at least 1 leaf: use None for no limit, or at least 1 (1 = never split)",
            ));
        }
        if self.patience == Some(0) {
            return Err(Error::param(
                "patience",
                0,
                "use None to wait for min_leaf_samples, or at least 1 episode",
            ));
        }
        if self.sample_steps == 0 {
            return Err(Error::param(
                "sample_steps",
                0,
                "a sample spans at least 1 step (default 1: the paper's eq. 1)",
            ));
        }
        if let Some(n) = &self.novelty {
            n.validate()?;
        }
        if let Some(g) = self.gate {
            if !(g.reset.is_finite() && g.reset > 0.0) {
                return Err(Error::param(
                    "gate.reset",
                    g.reset,
                    "the bar after a split must be a finite number > 0",
                ));
            }
            if !(g.decay > 0.0 && g.decay <= 1.0) {
                return Err(Error::param(
                    "gate.decay",
                    g.decay,
                    "the bar's decay per phase must be in (0, 1]",
                ));
            }
        }
        if self.reevaluate_after == 0 {
            return Err(Error::param(
                "reevaluate_after",
                0,
                "a leaf needs at least 1 new sample to be re-evaluated (default 1)",
            ));
        }
        Ok(())
    }
}

impl crate::checked::Check for UTreeParams {
    fn check(self) -> Result<Checked<Self>> {
        UTreeParams::check(self)
    }
}
