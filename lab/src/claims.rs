//! The paper's claims, checked on a reproduction's records: SANDS/SMGR
//! learn best and smallest, unbiased stores beat biased ones, SANDS is
//! faster than KS, and flat SARSA collapses against the midfielder.

use crate::api::Method;
use crate::record::{mean_of, Groups};
use std::fmt::Write as _;
use utree_envs::grid::Opponents;

fn verdict(holds: bool) -> &'static str {
    if holds {
        "holds"
    } else {
        "does not hold"
    }
}

/// One line per claim and opponent kind, under a heading.
pub fn claims(g: &Groups, kinds: &[Opponents]) -> String {
    use Method::*;
    let mut out = String::from("\n### The paper's claims on this run\n\n");
    let tree_methods = [Ks, Uks, Igr, Uigr, Smgr, Sands];
    let moves = |k, m| mean_of(g, k, m, |r| r.result.mean_length_last);
    for &k in kinds {
        let best = tree_methods
            .iter()
            .filter_map(|&m| moves(k, m).map(|v| (v, m)))
            .min_by(|a, b| a.0.total_cmp(&b.0));
        if let Some((v, m)) = best {
            let _ = writeln!(
                out,
                "- {k}: best tree method is {} ({v:.2} moves): SANDS/SMGR best {}",
                m.name().to_uppercase(),
                verdict(matches!(m, Smgr | Sands))
            );
        }
        for (b, u) in [(Ks, Uks), (Igr, Uigr)] {
            if let (Some(x), Some(y)) = (moves(k, b), moves(k, u)) {
                let _ = writeln!(
                    out,
                    "- {k}: {} {x:.2} vs {} {y:.2} moves: unbiased beats biased {}",
                    b.name().to_uppercase(),
                    u.name().to_uppercase(),
                    verdict(y < x)
                );
            }
        }
        let small = tree_methods
            .iter()
            .filter_map(|&m| mean_of(g, k, m, |r| r.result.leaves as f64).map(|v| (v, m)))
            .min_by(|a, b| a.0.total_cmp(&b.0));
        if let Some((v, m)) = small {
            let _ = writeln!(
                out,
                "- {k}: smallest trees: {} ({v:.0} leaves): SANDS/SMGR smallest {}",
                m.name().to_uppercase(),
                verdict(matches!(m, Smgr | Sands))
            );
        }
        let wall = |m| mean_of(g, k, m, |r| r.result.wall_s);
        if let (Some(s), Some(kt)) = (wall(Sands), wall(Ks)) {
            let _ = writeln!(
                out,
                "- {k}: SANDS {s:.1} s vs KS {kt:.1} s per run: SANDS faster than KS {}",
                verdict(s < kt)
            );
        }
    }
    if let (Some(s), Some(b)) = (moves(Opponents::Midfielder, Sarsa), moves(Opponents::Midfielder, Sands)) {
        let _ = writeln!(
            out,
            "- midfielder: flat SARSA {s:.1} vs SANDS {b:.2} moves: SARSA collapses {}",
            verdict(s > 2.0 * b)
        );
    }
    out
}
