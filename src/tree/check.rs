//! The structural invariants of a [`Tree`], checked after loading and in tests.

use super::{LeafId, Node, SampleStore, Tree};
use crate::q::max_value;

impl<S: SampleStore> Tree<S> {
    /// Check the structural invariants: every node is reached exactly once,
    /// leaf records point at their nodes, every sample lies in the region of
    /// the leaf that holds it, stores respect their capacity.
    pub fn check_invariants(&self) -> std::result::Result<(), String> {
        let mut seen = vec![0u32; self.nodes.len()];
        let mut stack = vec![0u32];
        while let Some(n) = stack.pop() {
            seen[n as usize] += 1;
            match self.nodes[n as usize] {
                Node::Split { left, right, .. } => {
                    stack.push(left);
                    stack.push(right);
                }
                Node::Leaf { leaf } => {
                    if self.leaves.get(leaf as usize).map(|l| l.node) != Some(n) {
                        return Err(format!("node {n} holds leaf {leaf}, whose record points elsewhere"));
                    }
                }
            }
        }
        if let Some(i) = seen.iter().position(|&s| s != 1) {
            return Err(format!("node {i} is reached {} times", seen[i]));
        }
        if self.links_from_nodes().map_err(|e| e.to_string())? != self.links {
            return Err("the lookup links disagree with the nodes".into());
        }
        for (li, l) in self.leaves.iter().enumerate() {
            l.store
                .check(l.samples.actions())
                .map_err(|e| format!("leaf {li}: {e}"))?;
            if self.vmax[li] != max_value(self.q(li as LeafId)) {
                return Err(format!("leaf {li}: cached max Q is stale"));
            }
            for i in 0..l.samples.len() {
                if self.lookup(&l.samples.obs(&self.coder, i)) != li as LeafId {
                    return Err(format!(
                        "sample {i} of leaf {li} has an observation that falls in another leaf"
                    ));
                }
            }
        }
        Ok(())
    }
}
