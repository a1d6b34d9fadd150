//! Tree exports: Graphviz DOT and readable rules, with feature names,
//! units and action names from the [`EnvSpec`](crate::env::EnvSpec).

use crate::policy::argmax;
use crate::store::SampleStore;
use crate::tree::{Node, NodeId, Tree};
use std::fmt::Write;

fn feature_label<S: SampleStore>(tree: &Tree<S>, f: usize) -> String {
    let feat = &tree.spec().features[f];
    if feat.unit.is_empty() {
        feat.name.clone()
    } else {
        format!("{} [{}]", feat.name, feat.unit)
    }
}

fn fmt_num(v: f64) -> String {
    let s = format!("{v:.4}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    s.to_string()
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
            } => {
                let _ = writeln!(
                    out,
                    "  n{i} [shape=box, label=\"{} <= {}\"];\n  n{i} -> n{left} [label=\"yes\"];\n  n{i} -> n{right} [label=\"no\"];",
                    feature_label(tree, feature as usize),
                    fmt_num(threshold)
                );
            }
            Node::Leaf { leaf } => {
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
