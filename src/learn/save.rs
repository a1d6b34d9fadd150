//! Freezing and saving the learners: a frozen policy
//! ([`FrozenTree`], [`FrozenTable`]) to act without the learner, and a
//! checkpoint (the whole learner, samples included) to resume training.
//! Both are self-describing files ([`crate::policy::Header`]); a checkpoint
//! resumes bit-identically to training that was never interrupted.

use super::{Sarsa, UTree};
use crate::env::EnvSpec;
use crate::error::{Error, Result};
use crate::policy::{check_fits, file_split, read_body, FileKind, FrozenTable, FrozenTree, Header};
use crate::split::Criterion;
use crate::tree::{SampleStore, StoreKind};
use serde::{Deserialize, Serialize};

/// The most episodes a checkpoint may claim to have learned: past any run
/// ([`MAX_EPISODES`](crate::train::MAX_EPISODES) is one run's limit).
pub(crate) const MAX_LEARNED_EPISODES: u64 = 1_000_000_000_000;

/// The largest |Q| rewards within ±[`MAX_REWARD`](crate::env::MAX_REWARD)
/// can give at discount `gamma` (`MAX_REWARD / (1 - gamma)`, twice over
/// for rounding), which a checkpoint's values must not pass.
pub(crate) fn max_q(gamma: f64) -> f64 {
    2.0 * crate::env::MAX_REWARD / (1.0 - gamma.min(1.0 - 1e-12))
}

fn params_value<P: Serialize>(p: &P) -> serde_json::Value {
    serde_json::to_value(p).unwrap_or(serde_json::Value::Null)
}

fn store_name(k: StoreKind) -> &'static str {
    match k {
        StoreKind::Biased => "biased",
        StoreKind::Unbiased => "unbiased",
    }
}

impl<C: Criterion, S: SampleStore> UTree<C, S> {
    /// The greedy policy of the tree as it is now, compacted: splits,
    /// Q-values, greedy actions and visit counts, no samples, and every
    /// split whose sides act alike merged away ([`FrozenTree::compacted`];
    /// [`FrozenTree::from_tree`] keeps every leaf).
    pub fn freeze(&self) -> FrozenTree {
        FrozenTree::from_tree(&self.tree, self.criterion.name(), params_value(&*self.params)).compacted()
    }

    fn header(&self) -> Header {
        let mut h = Header::new(
            FileKind::TreeCheckpoint,
            self.criterion.name(),
            params_value(&*self.params),
            self.tree.spec(),
        );
        h.store = Some(store_name(S::KIND).to_string());
        h
    }

    /// Save the whole learner (tree, samples, criterion, exploration state)
    /// as a checkpoint.
    pub fn to_json(&self) -> Result<String>
    where
        C: Serialize,
    {
        crate::policy::file_write(&self.header(), self)
    }

    /// A tree checkpoint's header names this learner's sample store.
    fn check_store(h: &Header) -> Result<()> {
        let want = store_name(S::KIND);
        if h.kind == FileKind::TreeCheckpoint && h.store.as_deref() != Some(want) {
            return Err(Error::Load(format!(
                "the checkpoint's tree keeps the {} store, not the {want} one asked for",
                h.store.as_deref().unwrap_or("unnamed")
            )));
        }
        Ok(())
    }

    /// The body's criterion is the one the header names.
    fn check_criterion(&self, h: &Header) -> Result<()> {
        if self.criterion.name() != h.method {
            return Err(Error::Load(format!(
                "the checkpoint names criterion `{}` but its body holds `{}`",
                h.method,
                self.criterion.name()
            )));
        }
        Ok(())
    }

    /// Load a checkpoint written by [`UTree::to_json`]. Fails when the file
    /// holds another kind, another criterion or another sample store than
    /// `UTree<C, S>`, or a tree that breaks its invariants.
    pub fn from_json(s: &str) -> Result<Self>
    where
        C: for<'de> Deserialize<'de>,
    {
        let (h, body) = file_split(s)?;
        Self::check_store(&h)?;
        let m: Self = read_body(&h, body, FileKind::TreeCheckpoint)?;
        m.check_criterion(&h)?;
        Ok(m)
    }

    /// Save the whole learner as a binary checkpoint (the same header and
    /// checks, the body as MessagePack compressed with zstd:
    /// [`crate::policy::binary`]); [`UTree::from_bytes`] reads it back.
    pub fn to_bytes(&self) -> Result<Vec<u8>>
    where
        C: Serialize,
    {
        crate::policy::binary::write(&self.header(), self)
    }

    /// Load a binary checkpoint written by [`UTree::to_bytes`], checked as
    /// [`UTree::from_json`] checks a JSON one.
    pub fn from_bytes(bytes: &[u8]) -> Result<Self>
    where
        C: for<'de> Deserialize<'de>,
    {
        let (h, body) = crate::policy::binary::split(bytes)?;
        Self::check_store(&h)?;
        let m: Self = crate::policy::binary::read_body(&h, &body, FileKind::TreeCheckpoint)?;
        m.check_criterion(&h)?;
        Ok(m)
    }

    /// Load a checkpoint ([`UTree::from_json`]) made for `spec`; the error
    /// names the first feature or action that differs.
    pub fn load_for(s: &str, spec: &EnvSpec) -> Result<Self>
    where
        C: for<'de> Deserialize<'de>,
    {
        let m = Self::from_json(s)?;
        check_fits(m.tree.spec(), spec)?;
        Ok(m)
    }
}

impl Sarsa {
    /// The greedy policy of the table as it is now: the visited cells'
    /// Q-values.
    pub fn freeze(&self) -> FrozenTable {
        let (cells, q) = self.visited_rows();
        FrozenTable::new(
            self.spec.clone(),
            params_value(&*self.params),
            self.params.bins,
            cells,
            q,
        )
        .expect("a learner's own table is valid")
    }

    /// The header of the table's checkpoint.
    fn header(&self) -> Header {
        Header::new(
            FileKind::TableCheckpoint,
            "sarsa",
            params_value(&*self.params),
            &self.spec,
        )
    }

    /// Save the whole learner as a checkpoint.
    pub fn to_json(&self) -> Result<String> {
        crate::policy::file_write(&self.header(), self)
    }

    /// Save the whole learner as a binary checkpoint ([`UTree::to_bytes`]).
    pub fn to_bytes(&self) -> Result<Vec<u8>> {
        crate::policy::binary::write(&self.header(), self)
    }

    /// Load a binary checkpoint written by [`Sarsa::to_bytes`].
    pub fn from_bytes(bytes: &[u8]) -> Result<Self> {
        let (h, body) = crate::policy::binary::split(bytes)?;
        crate::policy::binary::read_body(&h, &body, FileKind::TableCheckpoint)
    }

    /// Load a checkpoint written by [`Sarsa::to_json`].
    pub fn from_json(s: &str) -> Result<Self> {
        // The table is checked as it is read.
        let (h, body) = file_split(s)?;
        read_body(&h, body, FileKind::TableCheckpoint)
    }

    /// Load a checkpoint made for `spec`.
    pub fn load_for(s: &str, spec: &EnvSpec) -> Result<Self> {
        let m = Self::from_json(s)?;
        check_fits(&m.spec, spec)?;
        Ok(m)
    }
}

/// A U-Tree as it is read, checked in [`TryFrom`] before it becomes one.
#[derive(Deserialize)]
#[serde(bound(deserialize = "C: Deserialize<'de>, S: SampleStore"))]
pub(super) struct UTreeData<C, S> {
    params: crate::checked::Checked<super::UTreeParams>,
    criterion: C,
    tree: crate::tree::Tree<S>,
    eps: f64,
    episodes: u64,
    cur_leaf: crate::tree::LeafId,
    dirty: Vec<crate::tree::LeafId>,
    queued: Vec<bool>,
    stats: super::ProcessStats,
    /// Absent from files written before the reward scale: 0 (none seen).
    #[serde(default)]
    reward_scale: f64,
    /// Absent from files written before patience: every leaf waits from
    /// the file's episode count.
    #[serde(default)]
    since: Vec<u64>,
    /// Absent from files written before the yardstick's cache: empty.
    #[serde(default)]
    yardsticks: Vec<Vec<(u32, f64, u64)>>,
    /// Absent from files written before the growth gate: its reset value.
    #[serde(default)]
    bar: Option<f64>,
    /// Absent from files written before the count bonus: none.
    #[serde(default)]
    counts: super::Counts,
    /// Absent from files written before the count bonus: no signal yet.
    #[serde(default)]
    signal: bool,
    #[serde(default)]
    last_reward: Option<f64>,
}

impl<C: Criterion, S: SampleStore> TryFrom<UTreeData<C, S>> for UTree<C, S> {
    type Error = Error;
    /// The parameters were checked as they were read, and the tree
    /// ([`Tree::check_invariants`](crate::tree::Tree::check_invariants));
    /// here the criterion and the learner's own state.
    fn try_from(d: UTreeData<C, S>) -> Result<Self> {
        d.criterion.validate()?;
        let n = d.tree.n_leaves();
        let bad = |what: &str| Err(Error::Load(format!("corrupt checkpoint: {what}")));
        if d.tree.capacity() != d.params.capacity {
            return bad("the tree's leaf capacity is not the parameters' capacity");
        }
        if !(0.0..=1.0).contains(&d.eps) {
            return bad("the exploration rate is outside [0, 1]");
        }
        if d.cur_leaf as usize >= n || d.queued.len() != n {
            return bad("the current leaf or the evaluation queue does not fit the tree");
        }
        let mut in_queue = vec![false; n];
        for &l in &d.dirty {
            match in_queue.get_mut(l as usize) {
                Some(q) if !*q => *q = true,
                _ => return bad("the queue of leaves to evaluate names a leaf twice or past the tree"),
            }
        }
        if in_queue != d.queued {
            return bad("the queue of leaves to evaluate disagrees with its flags");
        }
        if !(d.reward_scale.is_finite() && d.reward_scale >= 0.0) {
            return bad("the reward scale is not a finite number >= 0");
        }
        if d.episodes > MAX_LEARNED_EPISODES {
            return bad("the episode count is past what any learner has run (more than 10^12)");
        }
        let q_max = max_q(d.params.gamma);
        if let Some(v) = (0..n as u32)
            .flat_map(|l| d.tree.q(l).iter())
            .find(|v| !(v.is_finite() && v.abs() <= q_max))
        {
            return Err(Error::Load(format!(
                "corrupt checkpoint: the Q-value {v} is beyond what rewards within ±{} can return at discount {} (±{q_max:e})",
                crate::env::MAX_REWARD,
                d.params.gamma
            )));
        }
        let since = match d.since.len() {
            0 => vec![d.episodes; n],
            len if len == n && d.since.iter().all(|&e| e <= d.episodes) => d.since,
            _ => return bad("the leaves' patience counters do not fit the tree or lie past its episode count"),
        };
        let n_features = d.tree.spec().n_features() as u32;
        let yardsticks = match d.yardsticks.len() {
            0 => vec![Vec::new(); n],
            len if len == n
                && d.yardsticks
                    .iter()
                    .flatten()
                    .all(|&(f, s, _)| f < n_features && s.is_finite()) =>
            {
                d.yardsticks
            }
            _ => return bad("the leaves' noise yardsticks do not fit the tree or its features"),
        };
        let bar = match d.bar {
            None => d.params.extensions.gate.map_or(1.0, |g| g.reset),
            Some(b) if b.is_finite() && b > 0.0 => b,
            Some(_) => return bad("the growth gate's bar is not a finite number > 0"),
        };
        Ok(UTree {
            params: d.params,
            criterion: d.criterion,
            tree: d.tree,
            eps: d.eps,
            held: Default::default(),
            episodes: d.episodes,
            cur_leaf: d.cur_leaf,
            dirty: d.dirty,
            queued: d.queued,
            stats: d.stats,
            reward_scale: d.reward_scale,
            since,
            yardsticks,
            bar,
            counts: d.counts,
            signal: d.signal,
            last_reward: d.last_reward.filter(|r| r.is_finite()),
            splitter: Default::default(),
            shuffled: Vec::new(),
            values: Vec::new(),
            unit: 1.0,
            traces: Default::default(),
            pending: Default::default(),
        })
    }
}
