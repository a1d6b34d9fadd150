//! Observation -> tree lookup -> leaf: the arena tree of a U-Tree. Internal
//! nodes test one feature against a threshold (`s_f <= t` goes left); every
//! leaf is an abstract state with its own Q-values and sample store.
//!
//! | file | what |
//! |---|---|
//! | this module | [`Tree`]: the arena partition, lookup, Q-values, split application |
//! | `leaf.rs` | [`Leaf`], [`ChildQ`] |
//! | `coder.rs` | [`Coder`]: the features' integer codes and the code histogram's layout |
//! | `sample.rs` | [`SampleBlock`]: a leaf's samples |
//! | `store.rs` | [`SampleStore`], [`BiasedStore`], [`UnbiasedStore`] |
//! | `view.rs` | [`TreeView`]: what exports read, for a learning or a frozen tree |
//! | [`export`] | Graphviz DOT and rule listings |

mod check;
pub(crate) use check::walk_nodes;
mod coder;
pub mod export;
mod leaf;
mod raw;
mod sample;
mod store;
mod view;

pub use coder::{Coder, MAX_CODED_RANGE};
pub use leaf::{ChildQ, Leaf};
pub use sample::SampleBlock;
pub use store::{Admit, BiasedStore, SampleStore, StoreKind, UnbiasedStore};
pub use view::TreeView;

use crate::env::EnvSpec;
use crate::error::{Error, Result};
use crate::q::max_value;
use crate::rng::Rng;
use serde::{Deserialize, Serialize};

/// Index of a node in the arena (the root is 0).
pub type NodeId = u32;
/// Index of a leaf (abstract state).
pub type LeafId = u32;

/// A tree node.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Node {
    /// Internal node: `obs[feature] <= threshold` goes to `left`.
    Split {
        /// Feature index.
        feature: u32,
        /// Threshold.
        threshold: f64,
        /// Child for `obs[feature] <= threshold`.
        left: NodeId,
        /// Child for `obs[feature] > threshold`.
        right: NodeId,
        /// Criterion score that made the split.
        score: f64,
    },
    /// A leaf.
    Leaf {
        /// The leaf's index.
        leaf: LeafId,
    },
}

/// Size figures of a tree.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TreeStats {
    /// Number of leaves.
    pub leaves: usize,
    /// Number of nodes (`2 * leaves - 1`).
    pub nodes: usize,
    /// Depth of the deepest leaf.
    pub max_depth: u32,
    /// Mean leaf depth.
    pub mean_depth: f64,
    /// Samples held by all leaves.
    pub samples: usize,
}

/// The hot copy of a node that lookups walk: 16 bytes (half a [`Node`]),
/// so that the descent of a large tree stays in cache. A split's children
/// are always allocated side by side: `right = left + 1`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Link {
    pub(crate) threshold: f64,
    /// Feature index, or [`Link::LEAF`].
    pub(crate) feature: u32,
    /// Left child of a split; the leaf's id for a leaf.
    pub(crate) left: NodeId,
}

impl Link {
    pub(crate) const LEAF: u32 = u32::MAX;
    const fn leaf(leaf: LeafId) -> Self {
        Link {
            threshold: 0.0,
            feature: Link::LEAF,
            left: leaf,
        }
    }
}

/// The tree: nodes, leaves, Q-values (`leaves x actions`, row-major) and samples.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "TreeData<S>", bound(deserialize = "S: SampleStore"))]
pub struct Tree<S> {
    spec: EnvSpec,
    nodes: Vec<Node>,
    /// `nodes` as lookups walk them (not saved: rebuilt on loading).
    #[serde(skip)]
    links: Vec<Link>,
    leaves: Vec<Leaf<S>>,
    q: Vec<f64>,
    /// `max_a Q(leaf, a)` per leaf, kept in step with `q`.
    vmax: Vec<f64>,
    capacity: usize,
    coder: Coder,
}

/// A saved tree as it is read, before its lookup links are rebuilt.
#[derive(Deserialize)]
struct TreeData<S> {
    spec: EnvSpec,
    nodes: Vec<Node>,
    leaves: Vec<Leaf<S>>,
    q: Vec<f64>,
    vmax: Vec<f64>,
    capacity: usize,
    coder: Coder,
}

/// A tree read from a file is checked whole ([`Tree::check_invariants`])
/// before it is used.
impl<S: SampleStore> TryFrom<TreeData<S>> for Tree<S> {
    type Error = Error;
    fn try_from(d: TreeData<S>) -> Result<Self> {
        let mut t = Tree {
            spec: d.spec,
            nodes: d.nodes,
            links: Vec::new(),
            leaves: d.leaves,
            q: d.q,
            vmax: d.vmax,
            capacity: d.capacity,
            coder: d.coder,
        };
        t.links = t.links_from_nodes()?;
        t.check_invariants()
            .map_err(|e| Error::Load(format!("corrupt tree: {e}")))?;
        for l in &mut t.leaves {
            l.samples.recount(&t.coder);
        }
        Ok(t)
    }
}

impl<S> Tree<S> {
    /// The lookup links of the nodes ([`links_of`]).
    fn links_from_nodes(&self) -> Result<Vec<Link>> {
        links_of(&self.nodes, self.spec.n_features())
    }
}

/// The lookup links of `nodes`: fails when a split's children are not side
/// by side, point past the arena, or test a feature past `n_features`.
pub(crate) fn links_of(nodes: &[Node], n_features: usize) -> Result<Vec<Link>> {
    let n = nodes.len() as u64;
    nodes
        .iter()
        .map(|node| match *node {
            Node::Leaf { leaf } => Ok(Link::leaf(leaf)),
            Node::Split {
                feature,
                threshold,
                left,
                right,
                ..
            } if u64::from(right) == u64::from(left) + 1 && u64::from(right) < n && (feature as usize) < n_features => {
                Ok(Link {
                    threshold,
                    feature,
                    left,
                })
            }
            Node::Split { left, right, .. } => Err(Error::Load(format!(
                "corrupt tree: a split's children {left}, {right} are not adjacent nodes of the {n}"
            ))),
        })
        .collect()
}

impl<S: SampleStore> Tree<S> {
    /// A one-leaf tree for `spec`, leaves holding `capacity` samples, Q = 0.
    pub fn new(spec: &EnvSpec, capacity: usize) -> Result<Self> {
        spec.validate()?;
        let n_actions = spec.n_actions();
        Ok(Tree {
            spec: spec.clone(),
            nodes: vec![Node::Leaf { leaf: 0 }],
            links: vec![Link::leaf(0)],
            leaves: vec![Leaf {
                node: 0,
                depth: 0,
                samples: SampleBlock::new(&Coder::new(spec), capacity),
                store: S::new(capacity, n_actions),
                fresh: 0,
                visits: 0,
            }],
            q: vec![0.0; n_actions],
            vmax: vec![0.0],
            capacity,
            coder: Coder::new(spec),
        })
    }

    /// The environment spec the tree was built for.
    pub fn spec(&self) -> &EnvSpec {
        &self.spec
    }
    /// Number of actions.
    #[inline]
    pub fn n_actions(&self) -> usize {
        self.spec.actions.len()
    }
    /// Number of leaves.
    #[inline]
    pub fn n_leaves(&self) -> usize {
        self.leaves.len()
    }
    /// All nodes (index = [`NodeId`]).
    pub fn nodes(&self) -> &[Node] {
        &self.nodes
    }
    /// All leaves (index = [`LeafId`]).
    pub fn leaves(&self) -> &[Leaf<S>] {
        &self.leaves
    }
    /// One leaf.
    pub fn leaf(&self, leaf: LeafId) -> &Leaf<S> {
        &self.leaves[leaf as usize]
    }
    /// Feature codes of the samples.
    pub fn coder(&self) -> &Coder {
        &self.coder
    }
    /// Store capacity of every leaf.
    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// The leaf-holding node reached from `from` by following `obs`.
    #[inline]
    pub fn descend(&self, from: NodeId, obs: &[f64]) -> NodeId {
        descend_links(&self.links, from, |f| obs[f])
    }

    /// The leaf of a node returned by [`Tree::descend`].
    #[inline]
    pub fn leaf_of_node(&self, node: NodeId) -> LeafId {
        let l = self.links[node as usize];
        assert!(l.feature == Link::LEAF, "node {node} is not a leaf");
        l.left
    }

    /// The leaf (abstract state) of an observation.
    #[inline]
    pub fn lookup(&self, obs: &[f64]) -> LeafId {
        self.leaf_of_node(self.descend(0, obs))
    }

    /// Q-values of a leaf.
    #[inline]
    pub fn q(&self, leaf: LeafId) -> &[f64] {
        let a = self.n_actions();
        &self.q[leaf as usize * a..(leaf as usize + 1) * a]
    }

    /// `max_a Q(leaf, a)`.
    #[inline]
    pub fn max_q(&self, leaf: LeafId) -> f64 {
        self.vmax[leaf as usize]
    }

    /// Set `Q(leaf, action)`.
    #[inline]
    pub fn set_q(&mut self, leaf: LeafId, action: usize, value: f64) {
        let a = self.n_actions();
        let l = leaf as usize;
        let old = std::mem::replace(&mut self.q[l * a + action], value);
        if value >= self.vmax[l] {
            self.vmax[l] = value;
        } else if old == self.vmax[l] {
            self.vmax[l] = max_value(&self.q[l * a..(l + 1) * a]);
        }
    }

    /// Set all Q-values of a leaf.
    pub fn set_q_row(&mut self, leaf: LeafId, values: &[f64]) {
        let a = self.n_actions();
        let l = leaf as usize;
        self.q[l * a..(l + 1) * a].copy_from_slice(values);
        self.vmax[l] = max_value(values);
    }

    /// Store a transition in `leaf` (the leaf of `obs`). `next_node` is a
    /// node on the path to the leaf of `next_obs` (the root will do).
    #[allow(clippy::too_many_arguments)]
    #[inline]
    pub fn add_sample(
        &mut self,
        leaf: LeafId,
        obs: &[f64],
        action: usize,
        reward: f64,
        next_obs: &[f64],
        done: bool,
        next_node: NodeId,
        rng: &mut Rng,
    ) {
        let steps = if done { 0 } else { 1 };
        self.add_sample_steps(leaf, obs, action, reward, next_obs, steps, next_node, rng);
    }

    /// Hint into the cache the record of `leaf` (no memory is read): the
    /// first step of [`prefetch_sample`](Self::prefetch_sample), as soon as
    /// the leaf is known.
    #[inline]
    pub fn prefetch_leaf(&self, leaf: LeafId) {
        if let Some(l) = self.leaves.get(leaf as usize) {
            let p = l as *const Leaf<S> as *const u8;
            for off in (0..std::mem::size_of::<Leaf<S>>()).step_by(64) {
                crate::mem::prefetch(p.wrapping_add(off));
            }
        }
    }

    /// Hint into the cache what [`add_sample_steps`](Self::add_sample_steps)
    /// will touch for a sample of `action` in `leaf`: the store's list for
    /// the action and the slot an append would write. Reads the leaf's
    /// record, so it pays best some time after [`prefetch_leaf`](Self::prefetch_leaf).
    #[inline]
    pub fn prefetch_sample(&self, leaf: LeafId, action: usize) {
        if let Some(l) = self.leaves.get(leaf as usize) {
            l.store.prefetch(action);
            l.samples.prefetch_append();
        }
    }

    /// Store a multi-step sample in `leaf`: `ret` is the discounted return
    /// of `steps` steps from `obs` (whose first action is `action`) and
    /// `next_obs` the observation after them; `steps = 0` when `next_obs` is
    /// terminal. `V(T) = ret + gamma^steps max_a Q(leaf(next_obs), a)`.
    #[allow(clippy::too_many_arguments)]
    #[inline]
    pub fn add_sample_steps(
        &mut self,
        leaf: LeafId,
        obs: &[f64],
        action: usize,
        ret: f64,
        next_obs: &[f64],
        steps: u8,
        next_node: NodeId,
        rng: &mut Rng,
    ) {
        let l = &mut self.leaves[leaf as usize];
        l.fresh = l.fresh.saturating_add(1);
        match l.store.admit(l.samples.len(), action, rng) {
            Admit::Append => {
                l.store.appended(l.samples.len(), action);
                l.samples
                    .push(&self.coder, obs, action, ret, next_obs, steps, next_node);
            }
            Admit::Replace(i) => l
                .samples
                .overwrite(&self.coder, i, obs, action, ret, next_obs, steps, next_node),
        }
    }

    /// `V(T)` (eq. 1) of every sample of `leaf`, into `out`: `r` when `s'`
    /// is terminal, else `r + gamma * max_a Q(leaf(s'), a)` (`gamma^k` for
    /// a `k`-step sample). Refreshes the samples' node hints.
    pub fn sample_values(&mut self, leaf: LeafId, gamma: f64, out: &mut Vec<f64>) {
        let links = &self.links;
        let vmax = &self.vmax;
        let coder = &self.coder;
        let block = &mut self.leaves[leaf as usize].samples;
        out.clear();
        for i in 0..block.len() {
            let r = block.reward(i);
            let steps = block.steps(i);
            let v = if steps == 0 {
                r
            } else {
                let hint = block.hint(i);
                let node = descend_links(links, hint, |f| block.next_feature(coder, i, f));
                if node != hint {
                    block.set_hint(i, node);
                }
                let l = links[node as usize].left as usize;
                let g = if steps == 1 { gamma } else { discount(gamma, steps) };
                r + g * vmax[l]
            };
            out.push(v);
        }
    }

    /// Replace `leaf` by an internal node testing `feature <= threshold`.
    /// The left child keeps the leaf's id, the right child gets a new one;
    /// each takes the parent's samples on its side. Returns `(left, right)`.
    /// `ChildQ::SampleMean` copies the parent's Q here, like `CopyParent`:
    /// the sample values live in the learner, which then sets the rows
    /// (`UTree::process`).
    pub fn split(
        &mut self,
        leaf: LeafId,
        feature: usize,
        threshold: f64,
        score: f64,
        child_q: ChildQ,
    ) -> Result<(LeafId, LeafId)> {
        if feature >= self.spec.n_features() || !threshold.is_finite() {
            return Err(Error::param(
                "split",
                format!("feature {feature} threshold {threshold}"),
                "feature must be an observation index and the threshold finite",
            ));
        }
        let a = self.n_actions();
        let cap = self.capacity;
        let parent = std::mem::take(&mut self.leaves[leaf as usize].samples);
        let (node, pdepth) = (self.leaves[leaf as usize].node, self.leaves[leaf as usize].depth);
        let mut lb = SampleBlock::new(&self.coder, cap);
        let mut rb = SampleBlock::new(&self.coder, cap);
        for i in 0..parent.len() {
            if parent.feature(&self.coder, i, feature) <= threshold {
                lb.push_from(&self.coder, &parent, i)
            } else {
                rb.push_from(&self.coder, &parent, i)
            }
        }
        let ls = self.leaves[leaf as usize].store.rebuilt(lb.actions());
        let rs = self.leaves[leaf as usize].store.rebuilt(rb.actions());
        let left_node = self.nodes.len() as NodeId;
        let right_node = left_node + 1;
        let right_leaf = self.leaves.len() as LeafId;
        self.nodes[node as usize] = Node::Split {
            feature: feature as u32,
            threshold,
            left: left_node,
            right: right_node,
            score,
        };
        self.nodes.push(Node::Leaf { leaf });
        self.nodes.push(Node::Leaf { leaf: right_leaf });
        self.links[node as usize] = Link {
            threshold,
            feature: feature as u32,
            left: left_node,
        };
        self.links.push(Link::leaf(leaf));
        self.links.push(Link::leaf(right_leaf));
        let depth = pdepth + 1;
        let visits = self.leaves[leaf as usize].visits;
        let (nl, nr) = (lb.len() as u128, rb.len() as u128);
        let left_visits = (visits as u128 * nl)
            .checked_div(nl + nr)
            .map_or(visits / 2, |v| v as u64);
        self.leaves[leaf as usize] = Leaf {
            node: left_node,
            depth,
            samples: lb,
            store: ls,
            fresh: 0,
            visits: left_visits,
        };
        self.leaves.push(Leaf {
            node: right_node,
            depth,
            samples: rb,
            store: rs,
            fresh: 0,
            visits: visits - left_visits,
        });
        match child_q {
            // The learner overwrites the sample-mean rows after the split.
            ChildQ::CopyParent | ChildQ::SampleMean => {
                let row: Vec<f64> = self.q(leaf).to_vec();
                self.q.extend_from_slice(&row);
                self.vmax.push(self.vmax[leaf as usize]);
            }
            ChildQ::Zero => {
                self.q.extend(std::iter::repeat_n(0.0, a));
                self.vmax.push(0.0);
                self.set_q_row(leaf, &vec![0.0; a]);
            }
        }
        Ok((leaf, right_leaf))
    }

    /// Count one step taken from `leaf` (what [`Leaf::visits`] reports).
    #[inline]
    pub fn count_visit(&mut self, leaf: LeafId) {
        let l = &mut self.leaves[leaf as usize];
        l.visits = l.visits.saturating_add(1);
    }

    /// Mark a leaf as evaluated (no fresh samples).
    pub fn mark_evaluated(&mut self, leaf: LeafId) {
        self.leaves[leaf as usize].fresh = 0;
    }

    /// Size figures.
    pub fn stats(&self) -> TreeStats {
        let max_depth = self.leaves.iter().map(|l| l.depth).max().unwrap_or(0);
        let mean_depth = self.leaves.iter().map(|l| l.depth as f64).sum::<f64>() / self.leaves.len() as f64;
        TreeStats {
            leaves: self.leaves.len(),
            nodes: self.nodes.len(),
            max_depth,
            mean_depth,
            samples: self.leaves.iter().map(|l| l.samples.len()).sum(),
        }
    }

    /// The axis-aligned box `[low, high]` per feature of a node's region
    /// (bounds `-inf/+inf` where no split constrains it). A leaf's region is
    /// `low < x <= high` on every feature.
    pub fn region(&self, target: NodeId) -> Vec<(f64, f64)> {
        let mut b = vec![(f64::NEG_INFINITY, f64::INFINITY); self.spec.n_features()];
        let mut path = Vec::new();
        if !self.path_to(0, target, &mut path) {
            return b;
        }
        for w in path.windows(2) {
            if let Node::Split {
                feature,
                threshold,
                left,
                ..
            } = self.nodes[w[0] as usize]
            {
                let f = feature as usize;
                if w[1] == left {
                    b[f].1 = b[f].1.min(threshold);
                } else {
                    b[f].0 = b[f].0.max(threshold);
                }
            }
        }
        b
    }

    fn path_to(&self, from: NodeId, target: NodeId, path: &mut Vec<NodeId>) -> bool {
        path.push(from);
        if from == target {
            return true;
        }
        if let Node::Split { left, right, .. } = self.nodes[from as usize] {
            if self.path_to(left, target, path) || self.path_to(right, target, path) {
                return true;
            }
        }
        path.pop();
        false
    }
}

/// `gamma^steps` for a multi-step sample, out of line so that the one-step
/// path does not compute it speculatively.
#[cold]
#[inline(never)]
fn discount(gamma: f64, steps: u8) -> f64 {
    gamma.powi(steps as i32)
}

/// The leaf-holding node reached from `from` over the lookup links, reading
/// feature `f` as `value(f)` (only the features tested on the way are read).
#[inline]
pub(crate) fn descend_links(links: &[Link], mut from: NodeId, value: impl Fn(usize) -> f64) -> NodeId {
    loop {
        let l = links[from as usize];
        if l.feature == Link::LEAF {
            return from;
        }
        // `v <= t` goes left, anything else (a NaN too) right.
        from = if value(l.feature as usize) <= l.threshold {
            l.left
        } else {
            l.left + 1
        };
    }
}
