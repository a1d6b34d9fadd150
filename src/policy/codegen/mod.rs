//! A frozen tree as source code: standalone functions, in Rust (`no_std`,
//! no dependencies) or C (a C99 header, `<stdint.h>` only), that map an
//! observation to the tree's greedy action, and, given the caller's uniform
//! draws, to the action of the tree's recommended [`ActMode`], so a robot's
//! controller runs the learned policy without this crate.
//!
//! The tree is emitted as three constant arrays, one entry per node (the
//! feature tested, its threshold, the left child, or for a leaf its index),
//! walked by a loop, and two per leaf (its greedy action, its Q-values):
//! the code grows linearly with the tree and compiles fast at any depth.
//! Thresholds and Q-values are printed so that they parse back to the same
//! `f64`, and a comparison goes the same way as in the tree (`x <= t`
//! left, anything else, NaN included, right), so the greedy function
//! agrees with [`Policy::act`](super::Policy::act) on every observation.
//! The mode function spells out [`Policy::act_with_uniforms`](super::Policy::act_with_uniforms)
//! step for step (the softmax with [`exp_nonpositive`](super::exp_nonpositive)),
//! so that, built without fused multiply-adds, it returns the same action
//! for the same observation and draws.
//!
//! | file | what |
//! |---|---|
//! | this module | the arrays, literals, names and the comment heading both languages |
//! | `rust.rs` | [`to_rust`] |
//! | `c.rs` | [`to_c`] |
//! | `table.rs` | [`table_to_c`], [`table_to_rust`]: a flat table, its discretiser included |

mod c;
mod rust;
mod table;

pub use c::to_c;
pub use rust::to_rust;
pub use table::{table_to_c, table_to_rust};

use super::{ActMode, FrozenTree};
use crate::error::{Error, Result};
use crate::tree::{Node, TreeView};
use std::fmt::Write;

/// The arrays of the generated code.
struct Arrays {
    /// Feature tested by each node (`u16::MAX` for a leaf).
    feature: Vec<u16>,
    /// Threshold of each node (0 for a leaf).
    threshold: Vec<f64>,
    /// Left child of each split; the leaf's index for a leaf.
    left: Vec<u32>,
    /// Greedy action of each leaf.
    greedy: Vec<usize>,
    /// Q-values of each leaf, row-major.
    q: Vec<f64>,
    /// Steps each leaf was visited while learning (0: no evidence of its own).
    visits: Vec<u64>,
}

/// The arrays of `tree`; an error when the tree is too wide for the
/// generated types.
fn arrays(tree: &FrozenTree) -> Result<Arrays> {
    let spec = TreeView::spec(tree);
    if spec.n_features() >= u16::MAX as usize {
        return Err(Error::param(
            "features",
            spec.n_features(),
            "code export supports fewer than 65535 observation features",
        ));
    }
    if spec.n_actions() > u16::MAX as usize {
        return Err(Error::param(
            "actions",
            spec.n_actions(),
            "code export supports at most 65535 actions",
        ));
    }
    let n_q = tree.n_leaves().checked_mul(spec.n_actions());
    if n_q.is_none_or(|n| n >= u32::MAX as usize) {
        return Err(Error::param(
            "leaves",
            tree.n_leaves(),
            "code export supports fewer than 2^32 Q-values (leaves times actions)",
        ));
    }
    let nodes = tree.nodes();
    let mut a = Arrays {
        feature: Vec::with_capacity(nodes.len()),
        threshold: Vec::with_capacity(nodes.len()),
        left: Vec::with_capacity(nodes.len()),
        greedy: (0..tree.n_leaves() as u32).map(|l| tree.greedy(l)).collect(),
        q: (0..tree.n_leaves() as u32)
            .flat_map(|l| TreeView::q(tree, l).to_vec())
            .collect(),
        visits: (0..tree.n_leaves() as u32).map(|l| TreeView::visits(tree, l)).collect(),
    };
    for n in nodes {
        match *n {
            Node::Split {
                feature: f,
                threshold: t,
                left: l,
                ..
            } => {
                a.feature.push(f as u16);
                a.threshold.push(t);
                a.left.push(l);
            }
            Node::Leaf { leaf } => {
                a.feature.push(u16::MAX);
                a.threshold.push(0.0);
                a.left.push(leaf);
            }
        }
    }
    Ok(a)
}

/// Values joined by `, `, 12 to a line, each line indented by 4 spaces.
fn list<T>(values: &[T], fmt: impl Fn(&T) -> String) -> String {
    values
        .chunks(12)
        .map(|c| format!("    {},", c.iter().map(&fmt).collect::<Vec<_>>().join(", ")))
        .collect::<Vec<_>>()
        .join("\n")
}

/// A float as a literal that parses back to the same `f64` in Rust and in
/// C (the shortest round-trip form, always with a `.` or exponent).
fn float_literal(v: f64) -> String {
    let s = format!("{v:?}");
    if s.contains(['.', 'e', 'E']) {
        s
    } else {
        format!("{s}.0")
    }
}

/// Check that `name` is a C and Rust identifier.
fn check_name(name: &str) -> Result<()> {
    let ok = name.chars().next().is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
    if ok {
        Ok(())
    } else {
        Err(Error::param(
            "name",
            format!("{name:?}"),
            "the function name must be an identifier: ASCII letters, digits and `_`, not starting with a digit",
        ))
    }
}

/// The recorded mode in words, for comments.
fn mode_words(mode: ActMode) -> String {
    match mode {
        ActMode::Greedy => "greedy (the draws are not used)".into(),
        ActMode::Softmax { tau } => format!("softmax over the leaf's Q-values at temperature {tau} (reads u1)"),
        ActMode::EpsilonSoft { epsilon } => {
            format!("epsilon-soft: a uniformly random action (from u2) when u1 < {epsilon}, else greedy")
        }
    }
}

/// The comment at the top of the generated code.
fn header_lines(tree: &FrozenTree, comment: &str) -> String {
    let spec = TreeView::spec(tree);
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{comment} Generated by utree {} from a frozen `{}` tree of {} leaves ({} nodes, depth {}; learned with {} leaves),",
        env!("CARGO_PKG_VERSION"),
        tree.method(),
        tree.n_leaves(),
        tree.nodes().len(),
        tree.max_depth(),
        tree.learned_leaves()
    );
    let _ = writeln!(
        out,
        "{comment} learned on `{}`. Do not edit: export it again instead.",
        spec.name
    );
    let _ = writeln!(out, "{comment} Recorded mode: {}.", mode_words(tree.mode()));
    let _ = writeln!(out, "{comment} Observation (index: feature):");
    for (i, f) in spec.features.iter().enumerate() {
        let _ = writeln!(out, "{comment}   {i}: {}", f.label());
    }
    let _ = writeln!(out, "{comment} Actions (returned index: name):");
    for (i, a) in spec.actions.iter().enumerate() {
        let _ = writeln!(out, "{comment}   {i}: {a}");
    }
    out
}
