//! [`TreeView`]: what the exports read from a tree, shared by the learning
//! [`Tree`] and the frozen [`FrozenTree`](crate::policy::FrozenTree).

use super::{LeafId, Node, NodeId, SampleStore, Tree};
use crate::env::EnvSpec;

/// A read-only view of a partition tree: its nodes, each leaf's Q-values and
/// visit count, and the spec that names features and actions.
pub trait TreeView {
    /// The environment spec the tree was built for.
    fn spec(&self) -> &EnvSpec;
    /// All nodes (index = [`NodeId`], the root is 0).
    fn nodes(&self) -> &[Node];
    /// Q-values of a leaf, one per action.
    fn q(&self, leaf: LeafId) -> &[f64];
    /// Number of leaves.
    fn n_leaves(&self) -> usize;
    /// Steps taken from a leaf while the tree learned ([`super::Leaf::visits`]).
    fn visits(&self, leaf: LeafId) -> u64;
    /// Samples a leaf holds; `None` for a tree without samples.
    fn samples(&self, _leaf: LeafId) -> Option<usize> {
        None
    }

    /// Every leaf with its region: one `(low, high]` interval per feature,
    /// `-inf`/`+inf` where no split bounds it, in depth-first order (left
    /// first). A leaf holds the observations with `low < x <= high` on every
    /// feature.
    fn leaf_regions(&self) -> Vec<(LeafId, Vec<(f64, f64)>)> {
        let nodes = self.nodes();
        let mut out = Vec::with_capacity(self.n_leaves());
        let mut stack: Vec<(NodeId, Vec<(f64, f64)>)> =
            vec![(0, vec![(f64::NEG_INFINITY, f64::INFINITY); self.spec().n_features()])];
        while let Some((n, b)) = stack.pop() {
            match nodes[n as usize] {
                Node::Split {
                    feature,
                    threshold,
                    left,
                    right,
                    ..
                } => {
                    let f = feature as usize;
                    let (mut lb, mut rb) = (b.clone(), b);
                    lb[f].1 = lb[f].1.min(threshold);
                    rb[f].0 = rb[f].0.max(threshold);
                    stack.push((right, rb));
                    stack.push((left, lb));
                }
                Node::Leaf { leaf } => out.push((leaf, b)),
            }
        }
        out
    }

    /// How many splits test each feature (index = feature).
    fn split_counts(&self) -> Vec<usize> {
        let mut c = vec![0; self.spec().n_features()];
        for n in self.nodes() {
            if let Node::Split { feature, .. } = n {
                c[*feature as usize] += 1;
            }
        }
        c
    }

    /// Depth of the deepest leaf (the root is depth 0).
    fn max_depth(&self) -> u32 {
        let nodes = self.nodes();
        let mut deepest = 0;
        let mut stack = vec![(0 as NodeId, 0u32)];
        while let Some((n, d)) = stack.pop() {
            match nodes[n as usize] {
                Node::Split { left, right, .. } => stack.extend([(left, d + 1), (right, d + 1)]),
                Node::Leaf { .. } => deepest = deepest.max(d),
            }
        }
        deepest
    }
}

impl<S: SampleStore> TreeView for Tree<S> {
    fn spec(&self) -> &EnvSpec {
        Tree::spec(self)
    }
    fn nodes(&self) -> &[Node] {
        Tree::nodes(self)
    }
    fn q(&self, leaf: LeafId) -> &[f64] {
        Tree::q(self, leaf)
    }
    fn n_leaves(&self) -> usize {
        Tree::n_leaves(self)
    }
    fn visits(&self, leaf: LeafId) -> u64 {
        self.leaf(leaf).visits
    }
    fn samples(&self, leaf: LeafId) -> Option<usize> {
        Some(self.leaf(leaf).samples.len())
    }
}
