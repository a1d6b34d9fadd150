//! Conservative Q-Improvement (CQI; Roth, Topin, Jamshidi and Veloso 2019,
//! arXiv 1907.01180): a decision tree grown by the return its splits buy,
//! with no sample store.
//!
//! Every leaf keeps Q-values, learned by Q-learning on the leaves, and for
//! each of its candidate splits a second pair of Q-rows, one per side,
//! learned from the same targets on the steps whose state falls on that
//! side. A candidate's utility is what acting greedily on each side would
//! gain over the leaf's greedy action `a*`, weighted by how often each side
//! is visited:
//!
//! `u = sum_i v_i (max_a Q_i(a) - Q_i(a*))`
//!
//! and a leaf's best candidate is worth `P(S) u`, with `P(S)` the leaf's
//! visit frequency. After every step the learner compares that worth, in
//! units of the reward scale, with a bar: above it, the leaf splits (the
//! children start from the candidate's side rows and visit shares) and the
//! bar goes back to [`CqiParams::bar_reset`]; otherwise the bar decays by
//! [`CqiParams::bar_decay`]. Visit frequencies are exponential averages over
//! steps ([`CqiParams::visit_decay`]).
//!
//! This project's one change to the published method: a leaf's candidate
//! thresholds sit at quantiles of the first observations it receives
//! ([`CqiParams::reservoir`]), not at fixed fractions of its box, so that a
//! feature with loose nominal bounds still gets thresholds where its states
//! are (docs/rules/utree.md). An option beyond it, off by default:
//! Watkins's Q(lambda) on the leaves ([`CqiParams::lambda`]).

mod save;

pub(crate) use save::CHECKPOINT_STORE;

use super::explore::{epsilon_z_greedy, EpsilonSchedule, Held};
use super::td::{check_lambda, check_td, sarsa_update, TdParams, Traces};
use crate::checked::{Check, Checked};
use crate::env::{EnvSpec, Status, Step};
use crate::error::{Error, Result};
use crate::q::{argmax, max_value};
use crate::rng::Rng;
use crate::train::Agent;
use crate::tree::{BiasedStore, ChildQ, LeafId, Tree};
use serde::{Deserialize, Serialize};

/// CQI hyper-parameters. Defaults: those of the authors' implementation
/// (alpha 0.1, visit decay 0.99, bar 1 decaying by 0.99 per step, 2
/// thresholds per feature), this library's discount and exploration, and
/// 32 observations per leaf before its thresholds are placed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CqiParams {
    /// Learning rate, in `(0, 1]`.
    pub alpha: f64,
    /// Discount, in `[0, 1]`.
    pub gamma: f64,
    /// Exploration schedule.
    pub epsilon: EpsilonSchedule,
    /// Per-step factor of the visit frequencies' exponential averages, in
    /// `(0, 1)`.
    pub visit_decay: f64,
    /// The bar right after a split, in units of the reward scale (> 0).
    pub bar_reset: f64,
    /// Factor applied to the bar after every step without a split, in
    /// `(0, 1]`.
    pub bar_decay: f64,
    /// Candidate thresholds per feature, at the quantiles `k / (n + 1)`
    /// of the leaf's first observations (>= 1).
    pub splits_per_feature: usize,
    /// Observations a leaf gathers before its thresholds are placed (>= 2).
    pub reservoir: usize,
    /// Stop splitting at this many leaves (`None`: no limit).
    pub max_leaves: Option<usize>,
    /// Trace decay of the leaves' Q-learning, in `[0, 1]` (an extension
    /// beyond the authors' method): 0, the default, is their one-step
    /// Q-learning; above 0, Watkins's Q(lambda), whose replacing traces over
    /// the leaves (not the candidates' side rows) are cut at every
    /// exploratory action. Left out of the JSON at 0, so that one-step
    /// CQI's files and run fingerprints are those written before the option.
    #[serde(default, skip_serializing_if = "crate::split::is_zero")]
    pub lambda: f64,
}

impl Default for CqiParams {
    fn default() -> Self {
        CqiParams {
            alpha: 0.1,
            gamma: 0.95,
            epsilon: EpsilonSchedule::default(),
            visit_decay: 0.99,
            bar_reset: 1.0,
            bar_decay: 0.99,
            splits_per_feature: 2,
            reservoir: 32,
            max_leaves: None,
            lambda: 0.0,
        }
    }
}

impl CqiParams {
    /// The defaults with the exploration fitted to a budget of `episodes`
    /// ([`EpsilonSchedule::for_budget`]).
    pub fn for_budget(episodes: usize) -> Self {
        CqiParams {
            epsilon: EpsilonSchedule::for_budget(episodes),
            ..Self::default()
        }
    }

    /// Validate.
    pub fn check(self) -> Result<Checked<Self>> {
        check_td(self.alpha, self.gamma)?;
        check_lambda(self.lambda)?;
        self.epsilon.validate()?;
        if !(self.visit_decay > 0.0 && self.visit_decay < 1.0) {
            return Err(Error::param(
                "visit_decay",
                self.visit_decay,
                "must be in (0, 1) (default 0.99)",
            ));
        }
        if !(self.bar_reset.is_finite() && self.bar_reset > 0.0) {
            return Err(Error::param(
                "bar_reset",
                self.bar_reset,
                "must be a finite number > 0 (default 1)",
            ));
        }
        if !(self.bar_decay > 0.0 && self.bar_decay <= 1.0) {
            return Err(Error::param(
                "bar_decay",
                self.bar_decay,
                "must be in (0, 1] (default 0.99)",
            ));
        }
        if !(1..=64).contains(&self.splits_per_feature) {
            return Err(Error::param(
                "splits_per_feature",
                self.splits_per_feature,
                "use 1 to 64 thresholds per feature (default 2)",
            ));
        }
        if !(2..=65_536).contains(&self.reservoir) {
            return Err(Error::param(
                "reservoir",
                self.reservoir,
                "a leaf gathers 2 to 65536 observations before its thresholds are placed (default 32)",
            ));
        }
        if self.max_leaves == Some(0) {
            return Err(Error::param("max_leaves", 0, "use None for no limit, or at least 1"));
        }
        Ok(Checked(self))
    }
}

impl Check for CqiParams {
    fn check(self) -> Result<Checked<Self>> {
        CqiParams::check(self)
    }
}

/// A candidate split of a leaf and its side statistics.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Candidate {
    feature: u32,
    threshold: f64,
    /// Side Q-rows: left (`s_f <= threshold`) then right, `2 x actions`.
    q: Vec<f64>,
    /// Visit shares of the two sides (exponential averages over the leaf's steps).
    visits: [f64; 2],
}

impl Candidate {
    /// `sum_i v_i (max_a Q_i(a) - Q_i(greedy))`.
    fn utility(&self, n_actions: usize, greedy: usize) -> f64 {
        let (l, r) = self.q.split_at(n_actions);
        self.visits[0] * (max_value(l) - l[greedy]) + self.visits[1] * (max_value(r) - r[greedy])
    }
}

/// What CQI keeps per leaf besides the tree's Q-values.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
struct LeafState {
    /// Visit frequency at step `at`.
    freq: f64,
    at: u64,
    /// The leaf's first observations (row-major), until its thresholds are placed.
    seen: Vec<f64>,
    cands: Vec<Candidate>,
}

/// The CQI learner: a [`Tree`] (without samples) and each leaf's candidates.
///
/// Deserialising one (a checkpoint, [`Cqi::from_json`]) checks it whole.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(try_from = "save::CqiData")]
pub struct Cqi {
    params: Checked<CqiParams>,
    tree: Tree<BiasedStore>,
    leaves: Vec<LeafState>,
    bar: f64,
    eps: f64,
    #[serde(skip)]
    held: Held,
    #[serde(skip)]
    traces: Traces,
    episodes: u64,
    steps: u64,
    splits: u64,
    reward_scale: f64,
    cur_leaf: LeafId,
}

impl Cqi {
    /// A one-leaf CQI tree for `spec`.
    pub fn new(spec: &EnvSpec, params: Checked<CqiParams>) -> Result<Self> {
        let tree = Tree::new(spec, 2)?;
        Ok(Cqi {
            bar: params.bar_reset,
            eps: params.epsilon.start,
            held: Held::default(),
            traces: Traces::default(),
            params,
            tree,
            leaves: vec![LeafState {
                freq: 1.0,
                ..LeafState::default()
            }],
            episodes: 0,
            steps: 0,
            splits: 0,
            reward_scale: 0.0,
            cur_leaf: 0,
        })
    }

    /// The tree (its leaves hold no samples).
    pub fn tree(&self) -> &Tree<BiasedStore> {
        &self.tree
    }
    /// The parameters.
    pub fn params(&self) -> &CqiParams {
        &self.params
    }
    /// Splits made.
    pub fn splits(&self) -> u64 {
        self.splits
    }
    /// The bar a leaf's best candidate must beat now.
    pub fn bar(&self) -> f64 {
        self.bar
    }

    /// The visit frequency of `leaf` now.
    fn freq(&self, leaf: LeafId) -> f64 {
        let l = &self.leaves[leaf as usize];
        l.freq * self.params.visit_decay.powf((self.steps - l.at) as f64)
    }

    /// Count a visit of `leaf` in its frequency.
    fn visit(&mut self, leaf: LeafId) {
        let f = self.freq(leaf);
        let l = &mut self.leaves[leaf as usize];
        l.freq = f + (1.0 - self.params.visit_decay);
        l.at = self.steps;
    }

    /// Place `leaf`'s thresholds once it has seen enough observations:
    /// per feature, `splits_per_feature` thresholds between distinct values
    /// at the quantiles `k / (n + 1)` of what it saw. A leaf whose
    /// observations leave no threshold starts a fresh set.
    fn place(&mut self, leaf: LeafId) {
        let d = self.tree.spec().n_features();
        let n = self.params.splits_per_feature;
        let l = &self.leaves[leaf as usize];
        if !l.cands.is_empty() || l.seen.len() < self.params.reservoir * d {
            return;
        }
        let row = self.tree.q(leaf).to_vec();
        let mut cands = Vec::new();
        let mut col = Vec::with_capacity(self.params.reservoir);
        for f in 0..d {
            col.clear();
            col.extend(l.seen.chunks(d).map(|o| o[f]));
            col.sort_by(f64::total_cmp);
            let discrete = self.tree.spec().features[f].is_discrete();
            let mut last = f64::NAN;
            for k in 1..=n {
                let Some(t) = threshold_near(&col, k * col.len() / (n + 1), discrete) else {
                    continue;
                };
                if t != last {
                    cands.push(Candidate {
                        feature: f as u32,
                        threshold: t,
                        q: [row.as_slice(), row.as_slice()].concat(),
                        visits: [0.5, 0.5],
                    });
                    last = t;
                }
            }
        }
        let l = &mut self.leaves[leaf as usize];
        if cands.is_empty() {
            // Every observation alike: gather a fresh set.
            l.seen.clear();
        }
        l.cands = cands;
    }

    /// Split `leaf` on candidate `k`: the children start from its side rows
    /// and share the leaf's visit frequency as its sides do.
    fn split(&mut self, leaf: LeafId, k: usize, worth: f64) -> Result<()> {
        let a = self.tree.n_actions();
        let d = self.tree.spec().n_features();
        let c = self.leaves[leaf as usize].cands[k].clone();
        let f = self.freq(leaf);
        let seen = std::mem::take(&mut self.leaves[leaf as usize].seen);
        let (l, r) = self
            .tree
            .split(leaf, c.feature as usize, c.threshold, worth, ChildQ::CopyParent)?;
        self.tree.set_q_row(l, &c.q[..a]);
        self.tree.set_q_row(r, &c.q[a..]);
        let share = c.visits[0] / (c.visits[0] + c.visits[1]).max(f64::MIN_POSITIVE);
        let mut sides = [Vec::new(), Vec::new()];
        for o in seen.chunks(d) {
            sides[usize::from(o[c.feature as usize] > c.threshold)].extend_from_slice(o);
        }
        let [sl, sr] = sides;
        let at = self.steps;
        self.leaves[l as usize] = LeafState {
            freq: f * share,
            at,
            seen: sl,
            cands: Vec::new(),
        };
        self.leaves.push(LeafState {
            freq: f * (1.0 - share),
            at,
            seen: sr,
            cands: Vec::new(),
        });
        self.splits += 1;
        self.traces.clear();
        Ok(())
    }

    /// Learn from one step in `leaf` with `reward` and the next leaf's best
    /// value `next_max` (0 after a terminal step), then split the leaf if
    /// its best candidate beats the bar.
    fn learn(&mut self, leaf: LeafId, obs: &[f64], action: usize, reward: f64, next_max: f64) -> Result<()> {
        let alpha = self.params.alpha;
        let vd = self.params.visit_decay;
        let a = self.tree.n_actions();
        let td = TdParams {
            alpha,
            gamma: self.params.gamma,
            lambda: self.params.lambda,
        };
        let y = sarsa_update(&mut self.tree, &mut self.traces, td, leaf, action, reward, next_max);
        let st = &mut self.leaves[leaf as usize];
        if st.cands.is_empty() {
            st.seen.extend_from_slice(obs);
            self.place(leaf);
        } else {
            for c in &mut st.cands {
                let side = usize::from(obs[c.feature as usize] > c.threshold);
                let v = &mut c.q[side * a + action];
                *v += alpha * (y - *v);
                c.visits[side] = c.visits[side] * vd + (1.0 - vd);
                c.visits[1 - side] *= vd;
            }
        }
        let full = self.params.max_leaves.is_some_and(|m| self.tree.n_leaves() >= m);
        let greedy = argmax(self.tree.q(leaf));
        let best = self.leaves[leaf as usize]
            .cands
            .iter()
            .enumerate()
            .map(|(k, c)| (k, c.utility(a, greedy)))
            .fold(None, |b: Option<(usize, f64)>, (k, u)| match b {
                Some((_, bu)) if bu >= u => b,
                _ => Some((k, u)),
            });
        let scale = if self.reward_scale > 0.0 {
            self.reward_scale
        } else {
            1.0
        };
        match best {
            Some((k, u)) if !full && self.freq(leaf) * u / scale > self.bar => {
                let worth = self.freq(leaf) * u / scale;
                self.split(leaf, k, worth)?;
                self.bar = self.params.bar_reset;
            }
            _ => self.bar *= self.params.bar_decay,
        }
        Ok(())
    }
}

/// A threshold between two distinct values of the sorted column `col`
/// nearest to position `i` (values `<= t` left), at least an eighth of the
/// column on each side; `None` when there is none.
fn threshold_near(col: &[f64], i: usize, discrete: bool) -> Option<f64> {
    let n = col.len();
    let min = (n / 8).max(1);
    let ok = |j: usize| j >= min && j + min <= n && col[j - 1] < col[j];
    let j = (0..n)
        .flat_map(|d| [i.checked_sub(d), i.checked_add(d)])
        .flatten()
        .find(|&j| j < n && ok(j))?;
    Some(if discrete {
        col[j - 1].floor() + 0.5
    } else {
        let t = col[j - 1] + (col[j] - col[j - 1]) / 2.0;
        if t >= col[j] {
            col[j - 1]
        } else {
            t
        }
    })
}

impl Cqi {
    /// The action in the current leaf: epsilon-greedy, held if the
    /// schedule says so.
    fn choose(&mut self, rng: &mut Rng) -> usize {
        epsilon_z_greedy(
            self.tree.q(self.cur_leaf),
            self.eps,
            self.params.epsilon.hold,
            &mut self.held,
            rng,
        )
    }
}

impl Agent for Cqi {
    fn begin_episode(&mut self, obs: &[f64], rng: &mut Rng) -> usize {
        self.cur_leaf = self.tree.lookup(obs);
        self.held.clear();
        self.traces.clear();
        self.choose(rng)
    }

    fn observe(&mut self, obs: &[f64], action: usize, step: Step, next_obs: &[f64], rng: &mut Rng) -> usize {
        let leaf = self.cur_leaf;
        self.tree.count_visit(leaf);
        self.reward_scale = self.reward_scale.max(step.reward.abs());
        self.steps += 1;
        self.visit(leaf);
        let next_leaf = self.tree.lookup(next_obs);
        let next_max = if step.status == Status::Terminated {
            0.0
        } else {
            self.tree.max_q(next_leaf)
        };
        // A failed split (never for a learning tree's own candidates) keeps
        // the tree as it was.
        let splits = self.splits;
        let _ = self.learn(leaf, obs, action, step.reward, next_max);
        // Only a split can have moved the next observation to another leaf.
        self.cur_leaf = if self.splits == splits {
            next_leaf
        } else {
            self.tree.lookup(next_obs)
        };
        let next = self.choose(rng);
        if !self.traces.is_empty() && self.tree.q(self.cur_leaf)[next] < self.tree.max_q(self.cur_leaf) {
            // Watkins's cut: what follows an exploratory action (one not
            // tied for the best) says nothing of the greedy policy's return.
            self.traces.clear();
        }
        next
    }

    fn end_episode(&mut self, _rng: &mut Rng) -> Result<()> {
        self.episodes += 1;
        self.eps = self.params.epsilon.next(self.eps);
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

#[cfg(test)]
mod tests;
