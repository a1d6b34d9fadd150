//! Saving CQI: the checkpoint (the whole learner, checked whole when it is
//! read) and the frozen policy.

use super::{Cqi, CqiParams, LeafState};
use crate::checked::Checked;
use crate::error::{Error, Result};
use crate::policy::{FileKind, FrozenTree, Header};
use crate::tree::{BiasedStore, LeafId, Tree};
use serde::Deserialize;

/// A CQI learner as it is read, checked in [`TryFrom`] before it becomes one.
#[derive(Deserialize)]
pub(super) struct CqiData {
    params: Checked<CqiParams>,
    tree: Tree<BiasedStore>,
    leaves: Vec<LeafState>,
    bar: f64,
    eps: f64,
    episodes: u64,
    steps: u64,
    splits: u64,
    reward_scale: f64,
    cur_leaf: LeafId,
}

impl TryFrom<CqiData> for Cqi {
    type Error = Error;
    fn try_from(d: CqiData) -> Result<Self> {
        let bad = |what: &str| Err(Error::Load(format!("corrupt CQI checkpoint: {what}")));
        let (n, a, dim) = (d.tree.n_leaves(), d.tree.n_actions(), d.tree.spec().n_features());
        if d.leaves.len() != n || d.cur_leaf as usize >= n {
            return bad("the leaves' states or the current leaf do not fit the tree");
        }
        let unit = |x: f64| (0.0..=1.0).contains(&x);
        let bar_ok = d.bar.is_finite() && d.bar > 0.0;
        let scale_ok = d.reward_scale.is_finite() && d.reward_scale >= 0.0;
        if !(unit(d.eps) && bar_ok && scale_ok) {
            return bad("the exploration rate, the bar or the reward scale is out of range");
        }
        for l in &d.leaves {
            if !unit(l.freq)
                || l.at > d.steps
                || l.seen.len() % dim.max(1) != 0
                || l.seen.iter().any(|v| !v.is_finite())
            {
                return bad("a leaf's visit frequency or first observations are out of range");
            }
            for c in &l.cands {
                if c.feature as usize >= dim
                    || !c.threshold.is_finite()
                    || c.q.len() != 2 * a
                    || c.q.iter().any(|v| !v.is_finite())
                    || !c.visits.iter().all(|&v| unit(v))
                {
                    return bad("a candidate split names a feature past the spec or holds values out of range");
                }
            }
        }
        Ok(Cqi {
            params: d.params,
            tree: d.tree,
            leaves: d.leaves,
            bar: d.bar,
            eps: d.eps,
            held: Default::default(),
            traces: Default::default(),
            episodes: d.episodes,
            steps: d.steps,
            splits: d.splits,
            reward_scale: d.reward_scale,
            cur_leaf: d.cur_leaf,
        })
    }
}

impl Cqi {
    /// The greedy policy of the tree as it is now, compacted
    /// ([`FrozenTree::compacted`]).
    pub fn freeze(&self) -> FrozenTree {
        FrozenTree::from_tree(
            &self.tree,
            "cqi",
            serde_json::to_value(&*self.params).unwrap_or_default(),
        )
        .compacted()
    }

    /// Save the whole learner as a checkpoint (a tree checkpoint whose
    /// method is `cqi` and whose store is `none`).
    pub fn to_json(&self) -> Result<String> {
        let mut h = Header::new(
            FileKind::TreeCheckpoint,
            "cqi",
            serde_json::to_value(&*self.params).unwrap_or_default(),
            self.tree.spec(),
        );
        h.store = Some(CHECKPOINT_STORE.to_string());
        crate::policy::file_write(&h, self)
    }

    /// Load a checkpoint written by [`Cqi::to_json`].
    pub fn from_json(s: &str) -> Result<Self> {
        let (h, body) = crate::policy::file_split(s)?;
        if h.kind == FileKind::TreeCheckpoint && (h.method != "cqi" || h.store.as_deref() != Some(CHECKPOINT_STORE)) {
            return Err(Error::Load(format!(
                "the checkpoint holds a `{}` tree, not a CQI one",
                h.method
            )));
        }
        crate::policy::read_body(&h, body, FileKind::TreeCheckpoint)
    }
}

/// The store a CQI checkpoint's header names: CQI keeps no samples.
pub(crate) const CHECKPOINT_STORE: &str = "none";
