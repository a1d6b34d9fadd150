//! The parent's running value shared with its children
//! ([`Extensions::parent_prior`](super::Extensions::parent_prior); not in
//! the paper): a split no longer throws the parent's experience away.
//!
//! After a split the parent node keeps a Q-row of its own, learned by the
//! same SARSA step from every step taken in either child while it is a
//! leaf; each child learns its own row from its own steps. The value the
//! child acts and bootstraps with is the shrinkage of its own row to the
//! parent's, per action,
//!
//! `Q(L, a) = (n(L, a) Q_own(L, a) + k Q_parent(P, a)) / (n(L, a) + k)`,
//!
//! with `n(L, a)` the steps of action `a` taken from `L` since it was made
//! and `k` the prior's strength in steps. A new child acts on its parent's
//! value, which keeps learning from both sides, and hands over to its own
//! as its own evidence grows. The tree's Q-rows hold these blended values,
//! so lookups, the processing phase and freezing read them unchanged.

use crate::error::{Error, Result};
use crate::tree::{LeafId, Node, NodeId, SampleStore, Tree};
use serde::{Deserialize, Serialize};

/// A leaf without a parent (the root while the tree is one leaf).
const NO_PARENT: NodeId = NodeId::MAX;

/// The learner's own and parents' rows behind the blended Q-values.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Shared {
    /// Per leaf and action, the leaf's own running value (row-major).
    own: Vec<f64>,
    /// Per leaf and action, the steps taken since the leaf was made.
    steps: Vec<u32>,
    /// Per node and action, the running value of a split node (rows of
    /// leaf nodes are unused).
    parent: Vec<f64>,
    /// Per leaf, its parent node ([`NO_PARENT`] for the root leaf).
    parent_of: Vec<NodeId>,
}

impl Shared {
    /// The rows of `tree` as it is: every leaf's own row its Q-row, every
    /// parent row 0 (the starting grid's splits are made before any step).
    pub(super) fn new<S: SampleStore>(tree: &Tree<S>) -> Self {
        let a = tree.n_actions();
        let mut parent_of = vec![NO_PARENT; tree.n_leaves()];
        for (id, node) in tree.nodes().iter().enumerate() {
            if let Node::Split { left, right, .. } = *node {
                for child in [left, right] {
                    if let Node::Leaf { leaf } = tree.nodes()[child as usize] {
                        parent_of[leaf as usize] = id as NodeId;
                    }
                }
            }
        }
        Shared {
            own: (0..tree.n_leaves() as LeafId)
                .flat_map(|l| tree.q(l).to_vec())
                .collect(),
            steps: vec![0; tree.n_leaves() * a],
            parent: vec![0.0; tree.nodes().len() * a],
            parent_of,
        }
    }

    /// Whether the rows fit `tree` (a checkpoint's check).
    pub(super) fn check<S: SampleStore>(&self, tree: &Tree<S>, q_max: f64) -> Result<()> {
        let (a, n) = (tree.n_actions(), tree.n_leaves());
        let fits = self.own.len() == n * a
            && self.steps.len() == n * a
            && self.parent.len() == tree.nodes().len() * a
            && self.parent_of.len() == n
            && self.parent_of.iter().enumerate().all(|(l, &p)| {
                p == NO_PARENT
                    || matches!(tree.nodes().get(p as usize), Some(Node::Split { left, right, .. })
                    if [*left, *right].iter().any(|&c| tree.nodes()[c as usize] == Node::Leaf { leaf: l as LeafId }))
            })
            && self
                .own
                .iter()
                .chain(&self.parent)
                .all(|v| v.is_finite() && v.abs() <= q_max);
        if fits {
            Ok(())
        } else {
            Err(Error::Load(
                "corrupt checkpoint: the shared parent values do not fit the tree".into(),
            ))
        }
    }

    /// The blended value of `(leaf, action)` with prior strength `k`.
    fn blend(&self, leaf: LeafId, action: usize, a: usize, k: f64) -> f64 {
        let i = leaf as usize * a + action;
        let p = self.parent_of[leaf as usize];
        if p == NO_PARENT {
            return self.own[i];
        }
        let n = f64::from(self.steps[i]);
        let prior = self.parent[p as usize * a + action];
        (n * self.own[i] + k * prior) / (n + k)
    }

    /// One SARSA step from `(leaf, action)` towards `target`: the leaf's
    /// own row and its parent's move by `alpha` times their errors, and the
    /// tree's Q-values of the leaf and of its sibling (when a leaf) become
    /// the new blends.
    pub(super) fn update<S: SampleStore>(
        &mut self,
        tree: &mut Tree<S>,
        leaf: LeafId,
        action: usize,
        target: f64,
        alpha: f64,
        k: f64,
    ) {
        let a = tree.n_actions();
        let i = leaf as usize * a + action;
        self.own[i] += alpha * (target - self.own[i]);
        self.steps[i] = self.steps[i].saturating_add(1);
        let p = self.parent_of[leaf as usize];
        if p == NO_PARENT {
            tree.set_q(leaf, action, self.own[i]);
            return;
        }
        let j = p as usize * a + action;
        self.parent[j] += alpha * (target - self.parent[j]);
        tree.set_q(leaf, action, self.blend(leaf, action, a, k));
        if let Node::Split { left, right, .. } = tree.nodes()[p as usize] {
            for child in [left, right] {
                if let Node::Leaf { leaf: s } = tree.nodes()[child as usize] {
                    if s != leaf {
                        let v = self.blend(s, action, a, k);
                        tree.set_q(s, action, v);
                    }
                }
            }
        }
    }

    /// After `tree` split `leaf` at `node` (the leaf's node before the
    /// split) into `(leaf, right)`: the node's row starts at `before`, the
    /// leaf's blended row before the split; the children's own rows start
    /// at the Q-rows the split gave them, with no steps of their own, so
    /// they act on the parent's row.
    pub(super) fn on_split<S: SampleStore>(
        &mut self,
        tree: &mut Tree<S>,
        node: NodeId,
        (leaf, right): (LeafId, LeafId),
        before: &[f64],
        k: f64,
    ) {
        let a = tree.n_actions();
        self.parent.resize(tree.nodes().len() * a, 0.0);
        self.parent[node as usize * a..(node as usize + 1) * a].copy_from_slice(before);
        self.own.resize(tree.n_leaves() * a, 0.0);
        self.steps.resize(tree.n_leaves() * a, 0);
        self.parent_of.resize(tree.n_leaves(), NO_PARENT);
        for child in [leaf, right] {
            let c = child as usize;
            self.own[c * a..(c + 1) * a].copy_from_slice(tree.q(child));
            self.steps[c * a..(c + 1) * a].fill(0);
            self.parent_of[c] = node;
            let row: Vec<f64> = (0..a).map(|x| self.blend(child, x, a, k)).collect();
            tree.set_q_row(child, &row);
        }
    }
}

/// Values summed along the path
/// ([`Extensions::path_values`](super::Extensions::path_values); not in the
/// paper): every node holds a correction to its parent's value, and a
/// leaf's Q-value is the sum of the corrections from the root down to it.
///
/// A SARSA step towards `target` fits the nodes of the path in turn, each
/// to what its ancestors leave unexplained: with `p` the sum of the
/// corrections above node `n`, `c(n, a) += alpha (target - p - c(n, a))`.
/// The root learns the mean target of every step, each node the residual
/// of its region, and a split starts its children at the parent's value
/// (correction 0 under [`ChildQ::CopyParent`](crate::tree::ChildQ)) while
/// the parent keeps learning from both sides. The tree's Q-rows hold the
/// sums: the rows of the leaves a step reads are summed afresh, every row
/// after each episode (before the processing phase).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PathValues {
    /// Per node and action, the node's correction (row-major).
    corr: Vec<f64>,
    /// Per node, its parent ([`NO_PARENT`] for the root).
    up: Vec<NodeId>,
}

impl PathValues {
    /// Corrections of `tree` as it is: each leaf's its Q-row, every split 0.
    pub(super) fn new<S: SampleStore>(tree: &Tree<S>) -> Self {
        let a = tree.n_actions();
        let nodes = tree.nodes();
        let mut up = vec![NO_PARENT; nodes.len()];
        let mut corr = vec![0.0; nodes.len() * a];
        for (id, node) in nodes.iter().enumerate() {
            match *node {
                Node::Split { left, right, .. } => {
                    up[left as usize] = id as NodeId;
                    up[right as usize] = id as NodeId;
                }
                Node::Leaf { leaf } => corr[id * a..(id + 1) * a].copy_from_slice(tree.q(leaf)),
            }
        }
        PathValues { corr, up }
    }

    /// Whether the corrections fit `tree` (a checkpoint's check).
    pub(super) fn check<S: SampleStore>(&self, tree: &Tree<S>, q_max: f64) -> Result<()> {
        let nodes = tree.nodes();
        let fits = self.corr.len() == nodes.len() * tree.n_actions()
            && self.up.len() == nodes.len()
            && self.up.iter().enumerate().all(|(id, &p)| {
                (id == 0 && p == NO_PARENT)
                    || matches!(nodes.get(p as usize), Some(Node::Split { left, right, .. })
                        if *left as usize == id || *right as usize == id)
            })
            && self.corr.iter().all(|v| v.is_finite() && v.abs() <= q_max);
        if fits {
            Ok(())
        } else {
            Err(Error::Load(
                "corrupt checkpoint: the path values do not fit the tree".into(),
            ))
        }
    }

    /// The nodes from the root down to `leaf`'s, into `path`.
    fn path<S: SampleStore>(&self, tree: &Tree<S>, leaf: LeafId, path: &mut Vec<NodeId>) {
        path.clear();
        let mut n = tree.leaf(leaf).node;
        while n != NO_PARENT {
            path.push(n);
            n = self.up[n as usize];
        }
        path.reverse();
    }

    /// Sum `leaf`'s corrections into its Q-row.
    pub(super) fn refresh_leaf<S: SampleStore>(&self, tree: &mut Tree<S>, leaf: LeafId, path: &mut Vec<NodeId>) {
        let a = tree.n_actions();
        self.path(tree, leaf, path);
        let mut row = vec![0.0; a];
        for &n in path.iter() {
            for (r, c) in row.iter_mut().zip(&self.corr[n as usize * a..(n as usize + 1) * a]) {
                *r += c;
            }
        }
        tree.set_q_row(leaf, &row);
    }

    /// Sum every leaf's corrections into its Q-row (one walk down the tree).
    pub(super) fn refresh_all<S: SampleStore>(&self, tree: &mut Tree<S>) {
        let a = tree.n_actions();
        let mut stack: Vec<(NodeId, Vec<f64>)> = vec![(0, vec![0.0; a])];
        while let Some((n, mut sum)) = stack.pop() {
            for (s, c) in sum.iter_mut().zip(&self.corr[n as usize * a..(n as usize + 1) * a]) {
                *s += c;
            }
            match tree.nodes()[n as usize] {
                Node::Leaf { leaf } => tree.set_q_row(leaf, &sum),
                Node::Split { left, right, .. } => {
                    stack.push((right, sum.clone()));
                    stack.push((left, sum));
                }
            }
        }
    }

    /// One SARSA step from `(leaf, action)` towards `target`: the path's
    /// corrections fitted from the root down, the leaf's Q-value their sum.
    pub(super) fn update<S: SampleStore>(
        &mut self,
        tree: &mut Tree<S>,
        leaf: LeafId,
        action: usize,
        target: f64,
        alpha: f64,
        path: &mut Vec<NodeId>,
    ) {
        let a = tree.n_actions();
        self.path(tree, leaf, path);
        let mut p = 0.0;
        for &n in path.iter() {
            let c = &mut self.corr[n as usize * a + action];
            *c += alpha * (target - p - *c);
            p += *c;
        }
        tree.set_q(leaf, action, p);
    }

    /// After `tree` split `leaf` at `node` into `(leaf, right)`, whose
    /// value was `before`: the children's corrections are their new Q-rows
    /// less `before`, the node's correction stays.
    pub(super) fn on_split<S: SampleStore>(
        &mut self,
        tree: &Tree<S>,
        node: NodeId,
        (leaf, right): (LeafId, LeafId),
        before: &[f64],
    ) {
        let a = tree.n_actions();
        self.corr.resize(tree.nodes().len() * a, 0.0);
        self.up.resize(tree.nodes().len(), NO_PARENT);
        for child in [leaf, right] {
            let c = tree.leaf(child).node as usize;
            self.up[c] = node;
            for (x, (q, b)) in tree.q(child).iter().zip(before).enumerate() {
                self.corr[c * a + x] = q - b;
            }
        }
    }
}
