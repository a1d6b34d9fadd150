//! Tree exports: Graphviz DOT and readable rules, with feature names,
//! units and action names from the [`EnvSpec`](crate::env::EnvSpec). Every
//! export reads a [`TreeView`], so a learning [`Tree`](super::Tree) and a
//! frozen [`FrozenTree`](crate::policy::FrozenTree) export alike.

use super::{LeafId, Node, NodeId, TreeView};
use crate::env::{Feature, FeatureKind};
use crate::q::argmax;
use std::fmt::Write;

fn feature_label<T: TreeView + ?Sized>(tree: &T, f: usize) -> String {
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
    pub fn of<T: TreeView + ?Sized>(tree: &T, node: NodeId) -> Self {
        let mut counts = vec![0usize; tree.spec().n_actions()];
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

/// A number as exports print it: at most 4 decimals, no trailing zeros.
pub fn fmt_num(v: f64) -> String {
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
fn dot_split<T: TreeView + ?Sized>(
    out: &mut String,
    tree: &T,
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

/// A leaf's DOT line: its greedy action, that action's Q and the sample
/// count (the visit count for a tree without samples).
fn dot_leaf<T: TreeView + ?Sized>(out: &mut String, tree: &T, i: NodeId, leaf: LeafId) {
    let q = tree.q(leaf);
    let a = argmax(q);
    let count = match tree.samples(leaf) {
        Some(n) => format!("n={n}"),
        None => format!("visits={}", tree.visits(leaf)),
    };
    let _ = writeln!(
        out,
        "  n{i} [shape=ellipse, style=filled, fillcolor=\"#e8f0fe\", label=\"L{leaf}: {}\\nQ={} {count}\"];",
        tree.spec().actions[a],
        fmt_num(q[a]),
    );
}

/// Graphviz DOT of the tree: internal nodes show their test, leaves their
/// greedy action, its Q-value and sample count.
pub fn to_dot<T: TreeView + ?Sized>(tree: &T) -> String {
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
pub fn to_dot_top<T: TreeView + ?Sized>(tree: &T, max_depth: u32) -> String {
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

/// One leaf as a rule: its region as one condition per bounded feature,
/// its greedy action and how often it was visited.
#[derive(Debug, Clone, PartialEq)]
pub struct Rule {
    /// The leaf.
    pub leaf: LeafId,
    /// Steps taken from the leaf while the tree learned.
    pub visits: u64,
    /// One condition per feature that the leaf's region bounds, in feature
    /// order (`ball_dist [m] <= 0.31`, `0.2 < x <= 0.5`, `cell = 3`).
    pub conditions: Vec<String>,
    /// The greedy action's name.
    pub action: String,
    /// Its Q-value.
    pub q: f64,
}

/// The condition `low < x <= high` on one feature, or `None` when the
/// interval bounds nothing the feature can take. Discrete features print
/// as integer ranges (`x = 3`, `2 <= x <= 4`).
fn condition(f: &Feature, low: f64, high: f64) -> Option<String> {
    let name = f.label();
    match f.kind {
        FeatureKind::Discrete { min, max } => {
            // `low < x <= high` over the integers in `min..=max`.
            let lo = if low.is_finite() {
                (low.floor() as i64).saturating_add(1).max(min)
            } else {
                min
            };
            let hi = if high.is_finite() {
                (high.floor() as i64).min(max)
            } else {
                max
            };
            match (lo == min, hi == max) {
                (true, true) => None,
                _ if lo == hi => Some(format!("{name} = {lo}")),
                _ if lo > hi => Some(format!("{name} in (empty)")),
                (true, false) => Some(format!("{name} <= {hi}")),
                (false, true) => Some(format!("{name} >= {lo}")),
                (false, false) => Some(format!("{lo} <= {name} <= {hi}")),
            }
        }
        FeatureKind::Continuous { .. } => match (low.is_finite(), high.is_finite()) {
            (false, false) => None,
            (false, true) => Some(format!("{name} <= {}", fmt_num(high))),
            (true, false) => Some(format!("{name} > {}", fmt_num(low))),
            (true, true) => Some(format!("{} < {name} <= {}", fmt_num(low), fmt_num(high))),
        },
    }
}

/// Every leaf as a [`Rule`], the most visited first (ties: lower leaf id
/// first).
pub fn rules<T: TreeView + ?Sized>(tree: &T) -> Vec<Rule> {
    let spec = tree.spec();
    let mut out: Vec<Rule> = tree
        .leaf_regions()
        .into_iter()
        .map(|(leaf, region)| {
            let q = tree.q(leaf);
            let a = argmax(q);
            Rule {
                leaf,
                visits: tree.visits(leaf),
                conditions: region
                    .iter()
                    .zip(&spec.features)
                    .filter_map(|(&(lo, hi), f)| condition(f, lo, hi))
                    .collect(),
                action: spec.actions[a].clone(),
                q: q[a],
            }
        })
        .collect();
    out.sort_by(|a, b| b.visits.cmp(&a.visits).then(a.leaf.cmp(&b.leaf)));
    out
}

/// The `limit` most visited leaves as rules, one line each:
/// `L12 (4.1% of visits): ball_dist [m] <= 0.31 and ... -> forward (Q=0.53)`;
/// `None` lists every leaf.
pub fn to_rules_top<T: TreeView + ?Sized>(tree: &T, limit: Option<usize>) -> String {
    let all = rules(tree);
    let total: u64 = all.iter().map(|r| r.visits).sum();
    let mut out = String::new();
    for r in all.iter().take(limit.unwrap_or(usize::MAX)) {
        let cond = if r.conditions.is_empty() {
            "always".to_string()
        } else {
            r.conditions.join(" and ")
        };
        let share = if total == 0 {
            "no visits".to_string()
        } else {
            format!("{:.1}% of visits", 100.0 * r.visits as f64 / total as f64)
        };
        let _ = writeln!(
            out,
            "L{} ({share}): {cond} -> {} (Q={})",
            r.leaf,
            r.action,
            fmt_num(r.q)
        );
    }
    out
}

/// Every leaf as one rule line ([`to_rules_top`] without a limit).
pub fn to_rules<T: TreeView + ?Sized>(tree: &T) -> String {
    to_rules_top(tree, None)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::env::{EnvSpec, Feature};
    use crate::tree::{BiasedStore, ChildQ, Tree};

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

    #[test]
    fn a_rule_gives_one_interval_per_feature() {
        let t = four_leaves();
        // Leaf of (-0.5, 0]: two splits on x along its path, one interval.
        let r = rules(&t);
        let lr = r
            .iter()
            .find(|r| r.conditions == ["-0.5 < x <= 0"])
            .expect("the leaf of (-0.5, 0]");
        assert_eq!(lr.action, "a1");
        let text = to_rules(&t);
        assert_eq!(text.lines().count(), 4, "{text}");
        assert!(text.lines().all(|l| l.matches(" x ").count() <= 1), "{text}");
    }

    #[test]
    fn rules_come_most_visited_first_and_the_limit_cuts() {
        let mut t = four_leaves();
        for _ in 0..5 {
            t.count_visit(2);
        }
        t.count_visit(3);
        let r = rules(&t);
        assert_eq!((r[0].leaf, r[0].visits), (2, 5));
        assert_eq!((r[1].leaf, r[1].visits), (3, 1));
        let top = to_rules_top(&t, Some(1));
        assert_eq!(top.lines().count(), 1);
        assert!(top.starts_with("L2 (83.3% of visits): "), "{top}");
    }

    #[test]
    fn discrete_conditions_are_integer_ranges() {
        let f = Feature::discrete("cell", 0, 9);
        assert_eq!(condition(&f, f64::NEG_INFINITY, f64::INFINITY), None);
        assert_eq!(condition(&f, 2.5, 3.5).as_deref(), Some("cell = 3"));
        assert_eq!(condition(&f, 1.5, 4.5).as_deref(), Some("2 <= cell <= 4"));
        assert_eq!(condition(&f, f64::NEG_INFINITY, 4.5).as_deref(), Some("cell <= 4"));
        assert_eq!(condition(&f, 4.5, f64::INFINITY).as_deref(), Some("cell >= 5"));
        // A bound at the range's end bounds nothing.
        assert_eq!(condition(&f, -0.5, 9.5), None);
        let c = Feature::continuous("x", 0.0, 1.0).with_unit("m");
        assert_eq!(condition(&c, 0.25, f64::INFINITY).as_deref(), Some("x [m] > 0.25"));
    }
}
