//! A leaf of the tree (an abstract state) and how the children of a split
//! start their Q-values.

use super::{NodeId, SampleBlock};
use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};

/// An abstract state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Leaf<S> {
    /// The node that holds this leaf.
    pub node: NodeId,
    /// Depth of that node (the root is 0).
    pub depth: u32,
    /// Samples of transitions that start in this leaf.
    pub samples: SampleBlock,
    /// Replacement policy of `samples`.
    pub store: S,
    /// Samples received since the leaf was last evaluated (saturating).
    pub fresh: u32,
    /// Steps taken from this leaf ([`Tree::count_visit`](super::Tree::count_visit)).
    /// A split shares its leaf's count between the children in proportion
    /// to the samples on each side.
    #[serde(default)]
    pub visits: u64,
}

/// How the children of a split start their Q-values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum ChildQ {
    /// Copy the parent's Q-values (**default**, the paper's).
    #[default]
    CopyParent,
    /// Start at zero.
    Zero,
    /// Each child's `Q(a)` is the mean `V(T)` of the parent's samples of
    /// action `a` on its side, where it holds at least `min_side` of them
    /// (the parent's `Q(a)` otherwise). **Not in the paper** (docs/rules/utree.md).
    SampleMean,
}

impl ChildQ {
    /// Every rule, the default first.
    pub const ALL: [ChildQ; 3] = [ChildQ::CopyParent, ChildQ::SampleMean, ChildQ::Zero];

    /// Short name, as [`FromStr`](std::str::FromStr) reads it: `copy`,
    /// `zero` or `mean`.
    pub fn name(self) -> &'static str {
        match self {
            ChildQ::CopyParent => "copy",
            ChildQ::Zero => "zero",
            ChildQ::SampleMean => "mean",
        }
    }
}

impl std::str::FromStr for ChildQ {
    type Err = Error;
    /// `copy`, `zero` or `mean` (case-insensitive).
    fn from_str(s: &str) -> Result<Self> {
        match s.trim().to_ascii_lowercase().as_str() {
            "copy" | "copyparent" | "copy-parent" => Ok(ChildQ::CopyParent),
            "zero" => Ok(ChildQ::Zero),
            "mean" | "samplemean" | "sample-mean" => Ok(ChildQ::SampleMean),
            _ => Err(Error::param(
                "child_q",
                s,
                "use `copy` (the parent's Q, default), `zero` or `mean` (each side's sample means)",
            )),
        }
    }
}
