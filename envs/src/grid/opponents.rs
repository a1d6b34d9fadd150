//! The opponent kinds and their random moves
//! (docs/rules/grid-football.md, "Opponent kinds").

use super::cell::Dir;
use serde::{Deserialize, Serialize};
use utree::{Error, Result};

/// How the two opponents move.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, PartialOrd, Ord)]
#[serde(rename_all = "lowercase")]
pub enum Opponents {
    /// Never move.
    Static,
    /// Each step Left or Right, uniformly (each keeps its row).
    Offender,
    /// Each step Left, Right, Up or Down, uniformly.
    Midfielder,
}

impl Opponents {
    /// All kinds.
    pub const ALL: [Opponents; 3] = [Opponents::Static, Opponents::Offender, Opponents::Midfielder];
    /// Number of random choices per opponent per step.
    pub fn choices(self) -> usize {
        match self {
            Opponents::Static => 1,
            Opponents::Offender => 2,
            Opponents::Midfielder => 4,
        }
    }
    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Opponents::Static => "static",
            Opponents::Offender => "offender",
            Opponents::Midfielder => "midfielder",
        }
    }
    /// Parse a lower-case name.
    pub fn parse(s: &str) -> Result<Self> {
        Opponents::ALL
            .into_iter()
            .find(|o| o.name() == s.to_ascii_lowercase())
            .ok_or_else(|| Error::param("opponents", s, "use static, offender or midfielder"))
    }
    /// The direction of random choice `c` (`c < choices()`), `None` = stay.
    #[inline]
    pub(super) fn dir(self, c: usize) -> Option<Dir> {
        match self {
            Opponents::Static => None,
            Opponents::Offender | Opponents::Midfielder => Some(Dir::ALL[c]),
        }
    }
}

impl std::fmt::Display for Opponents {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}
