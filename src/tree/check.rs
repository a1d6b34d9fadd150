//! The structural invariants of a [`Tree`], checked after loading and in tests.

use super::{Coder, LeafId, Node, NodeId, SampleStore, Tree};
use crate::q::max_value;

impl<S: SampleStore> Tree<S> {
    /// Check every invariant of a tree, in an order that never trusts a
    /// count before it is checked: the spec and the sample coder, the
    /// array lengths, every node reached exactly once from the root (a
    /// cycle or a shared child is an error, not a hang), leaf records that
    /// point at their nodes and depths, finite Q-values and a fresh cached
    /// max, stores of the tree's capacity, sample blocks whose columns,
    /// codes and node hints fit and whose code histograms count their keys,
    /// and every sample inside the region of the leaf that holds it.
    pub fn check_invariants(&self) -> std::result::Result<(), String> {
        self.spec.validate().map_err(|e| e.to_string())?;
        if self.coder != Coder::new(&self.spec) {
            return Err("the sample coder does not match the spec".into());
        }
        let (n_nodes, n_leaves, a) = (self.nodes.len(), self.leaves.len(), self.n_actions());
        if n_leaves == 0 || n_nodes != 2 * n_leaves - 1 {
            return Err(format!("{n_nodes} nodes for {n_leaves} leaves; a tree has 2 n - 1"));
        }
        if Some(self.q.len()) != n_leaves.checked_mul(a) || self.vmax.len() != n_leaves {
            return Err(format!(
                "{n_leaves} leaves of {a} actions with {} Q-values and {} cached maxima",
                self.q.len(),
                self.vmax.len()
            ));
        }
        walk_nodes(&self.nodes, self.spec.n_features(), |n, leaf, depth| {
            match self.leaves.get(leaf as usize) {
                Some(l) if l.node == n && l.depth == depth => Ok(()),
                _ => Err(format!("node {n} holds leaf {leaf}, whose record points elsewhere")),
            }
        })?;
        if self.links_from_nodes().map_err(|e| e.to_string())? != self.links {
            return Err("the lookup links disagree with the nodes".into());
        }
        if let Some(i) = self.q.iter().position(|v| !v.is_finite()) {
            return Err(format!("Q-value {i} is {}", self.q[i]));
        }
        for (li, l) in self.leaves.iter().enumerate() {
            let leaf = li as LeafId;
            if self.vmax[li] != max_value(self.q(leaf)) {
                return Err(format!("leaf {li}: cached max Q is stale"));
            }
            if !l.store.fits(self.capacity, a) {
                return Err(format!("leaf {li}: a sample store of another capacity or action count"));
            }
            l.samples
                .check(&self.coder, self.capacity, n_nodes)
                .map_err(|e| format!("leaf {li}: {e}"))?;
            l.samples
                .check_counts(&self.coder)
                .map_err(|e| format!("leaf {li}: {e}"))?;
            l.store
                .check(l.samples.actions())
                .map_err(|e| format!("leaf {li}: {e}"))?;
            for i in 0..l.samples.len() {
                if self.lookup(&l.samples.obs(&self.coder, i)) != leaf {
                    return Err(format!(
                        "sample {i} of leaf {li} has an observation that falls in another leaf"
                    ));
                }
                if l.samples.steps(i) > 0 {
                    let next = l.samples.next_obs(&self.coder, i);
                    if self.leaf_of_node(self.descend(l.samples.hint(i), &next)) != self.lookup(&next) {
                        return Err(format!(
                            "sample {i} of leaf {li} has a node hint off the path of its next observation"
                        ));
                    }
                }
            }
        }
        Ok(())
    }
}

/// Walk `nodes` from the root (node 0), checking that every node is
/// reached exactly once (a cycle or a shared child is an error, not a
/// hang), that child indices lie in the arena and that every split tests a
/// feature below `n_features` against a finite threshold; `leaf(node, leaf,
/// depth)` checks each leaf on the way.
pub(crate) fn walk_nodes(
    nodes: &[Node],
    n_features: usize,
    mut leaf: impl FnMut(NodeId, LeafId, u32) -> std::result::Result<(), String>,
) -> std::result::Result<(), String> {
    if nodes.is_empty() {
        return Err("no nodes".into());
    }
    let mut seen = vec![false; nodes.len()];
    let mut stack = vec![(0 as NodeId, 0u32)];
    while let Some((n, depth)) = stack.pop() {
        let slot = seen
            .get_mut(n as usize)
            .ok_or_else(|| format!("a child index {n} past the {} nodes", nodes.len()))?;
        if std::mem::replace(slot, true) {
            return Err(format!("node {n} is reached twice"));
        }
        match nodes[n as usize] {
            Node::Split {
                feature,
                threshold,
                left,
                right,
                ..
            } => {
                if feature as usize >= n_features || !threshold.is_finite() {
                    return Err(format!("node {n} tests feature {feature} <= {threshold}"));
                }
                stack.push((right, depth + 1));
                stack.push((left, depth + 1));
            }
            Node::Leaf { leaf: l } => leaf(n, l, depth)?,
        }
    }
    match seen.iter().position(|s| !s) {
        Some(i) => Err(format!("node {i} is not reached from the root")),
        None => Ok(()),
    }
}
