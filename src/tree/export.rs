//! Tree exports: Graphviz DOT and readable rules, with feature names,
//! units and action names from the [`EnvSpec`](crate::env::EnvSpec).

use super::{LeafId, Node, NodeId, SampleStore, Tree};
use crate::q::argmax;
use std::fmt::Write;

fn feature_label<S: SampleStore>(tree: &Tree<S>, f: usize) -> String {
    tree.spec().features[f].label()
}

/// The leaves of a subtree and how many of them take each greedy action:
/// what an export shows for a subtree it does not draw.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SubtreeActions {
    /// Leaves below the node.
    pub leaves: usize,
    /// Leaves whose greedy action is `a`, for every action `a`.
    pub counts: Vec<usize>,
}

impl SubtreeActions {
    /// Count the leaves below `node` by greedy action.
    pub fn of<S: SampleStore>(tree: &Tree<S>, node: NodeId) -> Self {
        let mut counts = vec![0usize; tree.n_actions()];
        let mut leaves = 0usize;
        let mut stack = vec![node];
        while let Some(j) = stack.pop() {
            match tree.nodes()[j as usize] {
                Node::Split { left, right, .. } => stack.extend([right, left]),
                Node::Leaf { leaf } => {
                    counts[argmax(tree.q(leaf))] += 1;
                    leaves += 1;
                }
            }
        }
        SubtreeActions { leaves, counts }
    }

    /// The `k` most common greedy actions as `name share%`, most common
    /// first (on ties the lower action index first).
    pub fn top(&self, actions: &[String], k: usize) -> Vec<String> {
        let mut order: Vec<usize> = (0..self.counts.len()).filter(|&a| self.counts[a] > 0).collect();
        order.sort_by_key(|&a| std::cmp::Reverse(self.counts[a]));
        order
            .iter()
            .take(k)
            .map(|&a| {
                format!(
                    "{} {:.0}%",
                    actions[a],
                    100.0 * self.counts[a] as f64 / self.leaves as f64
                )
            })
            .collect()
    }
}

fn fmt_num(v: f64) -> String {
    let s = format!("{v:.4}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    // A threshold within 0.00005 below zero (float noise in a midpoint
    // between opposite values) reads as 0, not -0.
    if s == "-0" {
        "0".to_string()
    } else {
        s.to_string()
    }
}

/// A split node's DOT line and its two edges.
fn dot_split<S: SampleStore>(
    out: &mut String,
    tree: &Tree<S>,
    i: NodeId,
    feature: u32,
    threshold: f64,
    left: NodeId,
    right: NodeId,
) {
    let _ = writeln!(
        out,
        "  n{i} [shape=box, label=\"{} <= {}\"];\n  n{i} -> n{left} [label=\"yes\"];\n  n{i} -> n{right} [label=\"no\"];",
        feature_label(tree, feature as usize),
        fmt_num(threshold)
    );
}

/// A leaf's DOT line: its greedy action, that action's Q and the sample count.
fn dot_leaf<S: SampleStore>(out: &mut String, tree: &Tree<S>, i: NodeId, leaf: LeafId) {
    let q = tree.q(leaf);
    let a = argmax(q);
    let _ = writeln!(
        out,
        "  n{i} [shape=ellipse, style=filled, fillcolor=\"#e8f0fe\", label=\"L{leaf}: {}\\nQ={} n={}\"];",
        tree.spec().actions[a],
        fmt_num(q[a]),
        tree.leaf(leaf).samples.len()
    );
}

/// Graphviz DOT of the tree: internal nodes show their test, leaves their
/// greedy action, its Q-value and sample count.
pub fn to_dot<S: SampleStore>(tree: &Tree<S>) -> String {
    let mut out = String::from("digraph utree {\n  node [fontname=\"Helvetica\", fontsize=10];\n");
    for (i, n) in tree.nodes().iter().enumerate() {
        match *n {
            Node::Split {
                feature,
                threshold,
                left,
                right,
                ..
            } => dot_split(&mut out, tree, i as NodeId, feature, threshold, left, right),
            Node::Leaf { leaf } => dot_leaf(&mut out, tree, i as NodeId, leaf),
        }
    }
    out.push_str("}\n");
    out
}

/// Graphviz DOT of the tree's top `max_depth` levels, for trees too big
/// to draw whole: the nodes down to depth `max_depth` (the root is depth 0)
/// are drawn as in [`to_dot`], and each subtree below is one grey box
/// with its leaf count and the greedy actions most common among its
/// leaves (with their share). `max_depth` at or above the tree's depth
/// gives the whole tree, with the same labels as [`to_dot`].
pub fn to_dot_top<S: SampleStore>(tree: &Tree<S>, max_depth: u32) -> String {
    let mut out = String::from("digraph utree {\n  node [fontname=\"Helvetica\", fontsize=10];\n");
    let mut stack: Vec<(NodeId, u32)> = vec![(0, 0)];
    while let Some((i, depth)) = stack.pop() {
        match tree.nodes()[i as usize] {
            Node::Split {
                feature,
                threshold,
                left,
                right,
                ..
            } if depth < max_depth => {
                dot_split(&mut out, tree, i, feature, threshold, left, right);
                stack.push((right, depth + 1));
                stack.push((left, depth + 1));
            }
            Node::Split { .. } => {
                let sub = SubtreeActions::of(tree, i);
                let (n, top) = (sub.leaves, sub.top(&tree.spec().actions, 2).join(", "));
                let _ = writeln!(
                    out,
                    "  n{i} [shape=box, style=\"filled,dashed\", fillcolor=\"#eeeeee\", label=\"subtree: {n} leaves\\n{top}\"];"
                );
            }
            Node::Leaf { leaf } => dot_leaf(&mut out, tree, i, leaf),
        }
    }
    out.push_str("}\n");
    out
}

/// One rule per leaf: `if f1 <= t and f2 > u then action (Q=..)`.
pub fn to_rules<S: SampleStore>(tree: &Tree<S>) -> String {
    let mut out = String::new();
    let mut path: Vec<(usize, bool, f64)> = Vec::new();
    rules_rec(tree, 0, &mut path, &mut out);
    out
}

fn rules_rec<S: SampleStore>(tree: &Tree<S>, node: NodeId, path: &mut Vec<(usize, bool, f64)>, out: &mut String) {
    match tree.nodes()[node as usize] {
        Node::Split {
            feature,
            threshold,
            left,
            right,
            ..
        } => {
            path.push((feature as usize, true, threshold));
            rules_rec(tree, left, path, out);
            path.pop();
            path.push((feature as usize, false, threshold));
            rules_rec(tree, right, path, out);
            path.pop();
        }
        Node::Leaf { leaf } => {
            let q = tree.q(leaf);
            let a = argmax(q);
            let cond = if path.is_empty() {
                "always".to_string()
            } else {
                path.iter()
                    .map(|&(f, le, t)| {
                        format!(
                            "{} {} {}",
                            feature_label(tree, f),
                            if le { "<=" } else { ">" },
                            fmt_num(t)
                        )
                    })
                    .collect::<Vec<_>>()
                    .join(" and ")
            };
            let _ = writeln!(
                out,
                "L{leaf}: if {cond} then {} (Q={})",
                tree.spec().actions[a],
                fmt_num(q[a])
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::env::{EnvSpec, Feature};
    use crate::tree::{BiasedStore, ChildQ};

    /// Four leaves at depth 2 on one feature; leaf `i`'s greedy action is
    /// `a1` for the two leftmost, `a0` for the others.
    fn four_leaves() -> Tree<BiasedStore> {
        let spec = EnvSpec {
            name: "dot".into(),
            features: vec![Feature::continuous("x", -1.0, 1.0)],
            actions: vec!["a0".into(), "a1".into()],
        };
        let mut t: Tree<BiasedStore> = Tree::new(&spec, 8).unwrap();
        let (l, r) = t.split(0, 0, 0.0, 1.0, ChildQ::CopyParent).unwrap();
        let (ll, lr) = t.split(l, 0, -0.5, 1.0, ChildQ::CopyParent).unwrap();
        let (rl, rr) = t.split(r, 0, 0.5, 1.0, ChildQ::CopyParent).unwrap();
        for leaf in [ll, lr] {
            t.set_q_row(leaf, &[0.0, 1.0]);
        }
        for leaf in [rl, rr] {
            t.set_q_row(leaf, &[1.0, 0.0]);
        }
        t
    }

    fn sorted_lines(s: &str) -> Vec<&str> {
        let mut v: Vec<&str> = s.lines().collect();
        v.sort_unstable();
        v
    }

    #[test]
    fn dot_top_collapses_the_subtrees_below_its_depth() {
        let t = four_leaves();
        let top = to_dot_top(&t, 1);
        assert_eq!(top.matches("subtree: 2 leaves").count(), 2, "{top}");
        assert_eq!(top.matches("a1 100%").count(), 1, "{top}");
        assert_eq!(top.matches("a0 100%").count(), 1, "{top}");
        assert!(!top.contains("ellipse"), "no leaf is drawn at depth 1: {top}");
        assert_eq!(top.matches(" -> ").count(), 2, "{top}");
        // Only the root at depth 0.
        let root = to_dot_top(&t, 0);
        assert!(
            root.contains("subtree: 4 leaves\\na0 50%, a1 50%") || root.contains("subtree: 4 leaves\\na1 50%, a0 50%"),
            "{root}"
        );
    }

    #[test]
    fn numbers_are_short_and_never_minus_zero() {
        assert_eq!(fmt_num(0.25), "0.25");
        assert_eq!(fmt_num(-1.5e-17), "0");
        assert_eq!(fmt_num(-0.00004), "0");
        assert_eq!(fmt_num(-0.0001), "-0.0001");
        assert_eq!(fmt_num(2.0), "2");
    }

    #[test]
    fn dot_top_at_full_depth_is_the_whole_tree() {
        let t = four_leaves();
        let full = to_dot(&t);
        for depth in [2, 3, 100] {
            assert_eq!(sorted_lines(&to_dot_top(&t, depth)), sorted_lines(&full));
        }
        assert_eq!(full.matches("ellipse").count(), 4);
    }
}
