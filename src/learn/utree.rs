//! The U-Tree learner: SARSA on the
//! tree's abstract states during episodes (sampling phase), and after every
//! episode a processing phase that re-values the samples of the leaves that
//! changed and splits those whose best candidate beats the threshold
//! ([`super::process`]).

use super::explore::{epsilon_z_greedy, Held};
use super::grid::seed_grid;
use super::process::ProcessStats;
use super::td::{sarsa_update, QValues, TdParams, Traces};
use super::UTreeParams;
use crate::checked::Checked;
use crate::env::{EnvSpec, Status, Step};
use crate::error::{Error, Result};
use crate::q::argmax;
use crate::rng::Rng;
use crate::split::{Criterion, Splitter};
use crate::train::Agent;
use crate::tree::{LeafId, SampleStore, StoreKind, Tree, TreeStats};
use serde::{Deserialize, Serialize};

/// A U-Tree learner, generic over its split criterion `C` and sample store `S`.
///
/// Deserialising one (through [`UTree::from_json`] or serde directly)
/// checks it whole: parameters, criterion, tree, exploration state.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(
    try_from = "super::save::UTreeData<C, S>",
    bound(deserialize = "C: Criterion + Deserialize<'de>, S: SampleStore")
)]
pub struct UTree<C, S> {
    pub(super) params: Checked<UTreeParams>,
    pub(super) criterion: C,
    pub(super) tree: Tree<S>,
    pub(super) eps: f64,
    #[serde(skip)]
    pub(super) held: Held,
    pub(super) episodes: u64,
    pub(super) cur_leaf: LeafId,
    /// Leaves that received samples since the last processing phase.
    pub(super) dirty: Vec<LeafId>,
    /// Whether a leaf is in `dirty`.
    pub(super) queued: Vec<bool>,
    pub(super) stats: ProcessStats,
    /// The largest absolute reward seen (0 before any non-zero reward):
    /// the unit the criteria see the values in ([`UTree::reward_scale`]).
    pub(super) reward_scale: f64,
    /// Per leaf, the episode count when it was made or last evaluated
    /// (the start of its patience, [`Extensions::patience`](super::Extensions::patience)).
    pub(super) since: Vec<u64>,
    /// Per leaf, the noise yardsticks computed since its last split:
    /// `(feature, score, the leaf's visits then)`.
    pub(super) yardsticks: Vec<Vec<(u32, f64, u64)>>,
    /// The growth gate's bar ([`Gate`](super::Gate); 1 without a gate).
    pub(super) bar: f64,
    /// Visits of the count bonus's cells ([`Novelty`](super::Novelty)).
    pub(super) counts: super::Counts,
    /// Whether the task has given its first signal (a terminal step or a
    /// change of reward), which ends the count bonus.
    pub(super) signal: bool,
    /// The reward of the last step (`None` before any).
    pub(super) last_reward: Option<f64>,
    #[serde(skip)]
    pub(super) splitter: Splitter,
    /// Scratch of the noise yardstick's shuffled values.
    #[serde(skip)]
    pub(super) shuffled: Vec<f64>,
    #[serde(skip)]
    pub(super) values: Vec<f64>,
    /// The value unit of the current processing phase ([`UTree::value_unit`]).
    #[serde(skip)]
    pub(super) unit: f64,
    #[serde(skip)]
    pub(super) traces: Traces,
    /// Steps of the current episode not yet stored (`sample_steps > 1`).
    #[serde(skip)]
    pub(super) pending: std::collections::VecDeque<Pending>,
}

/// A step waiting for the rest of its multi-step sample.
#[derive(Debug, Clone)]
pub(super) struct Pending {
    leaf: LeafId,
    obs: Vec<f64>,
    action: usize,
    reward: f64,
}

impl<C: Criterion, S: SampleStore> UTree<C, S> {
    /// A one-leaf U-Tree for `spec`.
    pub fn new(spec: &EnvSpec, params: Checked<UTreeParams>, criterion: C) -> Result<Self> {
        // A criterion read from a file skipped its constructor's checks.
        criterion.validate()?;
        let mut tree = Tree::new(spec, params.capacity)?;
        if S::KIND == StoreKind::Unbiased && params.capacity < spec.n_actions() {
            return Err(Error::param(
                "capacity",
                params.capacity,
                format!(
                    "the unbiased store needs at least one sample per action ({} actions)",
                    spec.n_actions()
                ),
            ));
        }
        seed_grid(&mut tree, spec, params.extensions.initial_bins)?;
        let queued = vec![false; tree.n_leaves()];
        let bar = params.extensions.gate.map_or(1.0, |g| g.reset);
        Ok(UTree {
            eps: params.epsilon.start,
            held: Held::default(),
            params,
            criterion,
            tree,
            episodes: 0,
            cur_leaf: 0,
            dirty: Vec::new(),
            since: vec![0; queued.len()],
            yardsticks: vec![Vec::new(); queued.len()],
            bar,
            counts: Default::default(),
            signal: false,
            last_reward: None,
            queued,
            stats: ProcessStats::default(),
            reward_scale: 0.0,
            splitter: Splitter::new(),
            shuffled: Vec::new(),
            values: Vec::new(),
            unit: 1.0,
            traces: Traces::default(),
            pending: Default::default(),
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
        self.pending.push_back(Pending {
            leaf,
            obs: obs.to_vec(),
            action,
            reward: step.reward,
        });
        let ended = step.status != Status::Running;
        let terminal = step.status == Status::Terminated;
        // With leaf returns, every pending sample started in this leaf
        // (a change of leaf ends them all): they end when the next state is
        // in another leaf.
        let left = self.params.extensions.leaf_returns && !ended && self.tree.leaf_of_node(next_node) != leaf;
        let flush = ended || left;
        let n = self.params.extensions.sample_steps as usize;
        let gamma = self.params.gamma;
        while self.pending.len() == n || (flush && !self.pending.is_empty()) {
            let ret = self.pending.iter().rev().fold(0.0, |acc, p| p.reward + gamma * acc);
            let k = if terminal { 0 } else { self.pending.len() as u8 };
            let p = self.pending.pop_front().expect("not empty");
            self.store(p.leaf, &p.obs, p.action, ret, next_obs, k, next_node, rng);
            if !flush {
                break;
            }
        }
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
    /// Processing-phase counters.
    pub fn process_stats(&self) -> ProcessStats {
        self.stats
    }
    /// Episodes completed.
    pub fn episodes(&self) -> u64 {
        self.episodes
    }
    /// The step as the learner sees it: with a count bonus
    /// ([`Novelty`](super::Novelty)), its reward plus the bonus of the cell
    /// of `next_obs`, until the task's first signal (a terminal step or a
    /// change of reward) when the bonus stops there.
    fn with_bonus(&mut self, step: Step, next_obs: &[f64]) -> Step {
        let Some(nv) = self.params.extensions.novelty else {
            return step;
        };
        if nv.until_signal && self.signal {
            return step;
        }
        if step.status == Status::Terminated || self.last_reward.is_some_and(|r| r != step.reward) {
            self.signal = true;
        }
        self.last_reward = Some(step.reward);
        if nv.until_signal && self.signal {
            return step;
        }
        let unit = if self.reward_scale > 0.0 {
            self.reward_scale
        } else {
            1.0
        };
        let bonus = self.counts.visit(self.tree.spec(), &nv, unit, next_obs);
        Step {
            reward: step.reward + bonus,
            ..step
        }
    }

    /// The growth gate's bar now ([`Gate`](super::Gate)).
    pub fn bar(&self) -> f64 {
        self.bar
    }
    /// Whether the task has given its first signal (a terminal step or a
    /// change of reward), which ends a count bonus with
    /// [`Novelty::until_signal`](super::Novelty::until_signal); watched
    /// only while a count bonus is paid.
    pub fn signal_seen(&self) -> bool {
        self.signal
    }
}

impl<C: Criterion, S: SampleStore> Agent for UTree<C, S> {
    fn begin_episode(&mut self, obs: &[f64], rng: &mut Rng) -> usize {
        self.traces.clear();
        self.pending.clear();
        self.cur_leaf = self.tree.lookup(obs);
        self.held.clear();
        let a = epsilon_z_greedy(
            self.tree.q(self.cur_leaf),
            self.eps,
            self.params.epsilon.hold,
            &mut self.held,
            rng,
        );
        self.tree.prefetch_leaf(self.cur_leaf);
        a
    }

    fn observe(&mut self, obs: &[f64], action: usize, step: Step, next_obs: &[f64], rng: &mut Rng) -> usize {
        let leaf = self.cur_leaf;
        self.tree.count_visit(leaf);
        // The sample goes to `leaf`, whose record was hinted when `action`
        // was chosen; hint its store now, so that the misses overlap the
        // lookup of the next leaf.
        self.tree.prefetch_sample(leaf, action);
        let terminal = step.status == Status::Terminated;
        self.reward_scale = self.reward_scale.max(step.reward.abs());
        let step = self.with_bonus(step, next_obs);
        let (next_q, next_node, next_action) = if terminal {
            (0.0, 0, 0)
        } else {
            let node = self.tree.descend(0, next_obs);
            let nl = self.tree.leaf_of_node(node);
            let na = epsilon_z_greedy(self.tree.q(nl), self.eps, self.params.epsilon.hold, &mut self.held, rng);
            self.cur_leaf = nl;
            self.tree.prefetch_leaf(nl);
            (self.tree.q(nl)[na], node, na)
        };
        if self.params.extensions.sample_steps > 1 {
            self.store_multi_step(leaf, obs, action, step, next_obs, next_node, rng);
        } else {
            let steps = if terminal { 0 } else { 1 };
            self.store(leaf, obs, action, step.reward, next_obs, steps, next_node, rng);
        }
        let td = TdParams {
            alpha: self.params.alpha,
            gamma: self.params.gamma,
            lambda: self.params.extensions.lambda,
        };
        sarsa_update(&mut self.tree, &mut self.traces, td, leaf, action, step.reward, next_q);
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

impl<S: SampleStore> QValues for Tree<S> {
    #[inline]
    fn q(&self, leaf: LeafId, action: usize) -> f64 {
        Tree::q(self, leaf)[action]
    }
    #[inline]
    fn set_q(&mut self, leaf: LeafId, action: usize, value: f64) {
        Tree::set_q(self, leaf, action, value);
    }
}
