//! Markdown tables: the reproduction's tables 1-3 beside the paper's
//! figures and the exact optimum, and a small table writer.

use crate::api::{ChildQ, Method};
use crate::grid::{paper, Exact};
use crate::record::{cell, group, Record};
use crate::stats::{fmt_ci, mean_ci};
use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;
use utree_envs::grid::Opponents;

/// A markdown table: a header row, the separator, then the rows.
pub fn markdown(header: &[&str], rows: &[Vec<String>]) -> String {
    let mut out = format!("| {} |\n|", header.join(" | "));
    for _ in header {
        out.push_str("---|");
    }
    out.push('\n');
    for r in rows {
        let _ = writeln!(out, "| {} |", r.join(" | "));
    }
    out
}

/// The reproduction's tables (moves, leaves, greedy policy, time), its
/// settings and the paper's claims checked on it.
pub fn tables(records: &[Record], exact: &BTreeMap<Opponents, Exact>) -> String {
    let g = group(records);
    let kinds: Vec<Opponents> = Opponents::ALL
        .into_iter()
        .filter(|k| g.keys().any(|(kk, _)| kk == k))
        .collect();
    let methods: Vec<Method> = Method::ALL
        .into_iter()
        .filter(|m| g.keys().any(|(_, mm)| mm == m))
        .collect();
    let runs = g.values().map(|v| v.len()).max().unwrap_or(0);
    let episodes = records.first().map(|r| r.result.episodes).unwrap_or(0);
    let mut out = String::new();
    let _ = writeln!(
        out,
        "Grid football, {episodes} episodes per run, up to {runs} runs per cell; mean ± 95% CI (Student t). Paper figures in brackets.\n"
    );
    let header = |out: &mut String, extra: &str| {
        let _ = write!(out, "| opponents |");
        for m in &methods {
            let _ = write!(out, " {} |", m.name().to_uppercase());
        }
        let _ = writeln!(out, "{extra}");
        let _ = write!(out, "|---|");
        for _ in &methods {
            let _ = write!(out, "---|");
        }
        let _ = writeln!(out, "{}", if extra.is_empty() { "" } else { "---|" });
    };
    let _ = writeln!(
        out,
        "### Table 1: moves per episode, mean over the last 10% of episodes\n"
    );
    header(&mut out, " exact eps-soft optimum |");
    for &k in &kinds {
        let _ = write!(out, "| {k} |");
        for &m in &methods {
            let v = cell(&g, k, m, |r| Some(r.result.mean_length_last));
            let _ = write!(out, " {} [{}] |", fmt_ci(mean_ci(&v), 2), paper(m, k).0);
        }
        let opt = exact
            .get(&k)
            .map(|e| format!("{:.4}", e.eps_soft_moves))
            .unwrap_or("-".into());
        let _ = writeln!(out, " {opt} |");
    }
    let _ = writeln!(
        out,
        "\n### Table 2: leaves of the learned trees (flat table states for SARSA)\n"
    );
    header(&mut out, "");
    for &k in &kinds {
        let _ = write!(out, "| {k} |");
        for &m in &methods {
            let v = cell(&g, k, m, |r| Some(r.result.leaves as f64));
            let _ = write!(out, " {} [{}] |", fmt_ci(mean_ci(&v), 0), paper(m, k).1);
        }
        let _ = writeln!(out);
    }
    let _ = writeln!(
        out,
        "\n### Greedy policy after learning: exact expected moves (capped at 1000)\n"
    );
    header(&mut out, " exact greedy optimum |");
    for &k in &kinds {
        let _ = write!(out, "| {k} |");
        for &m in &methods {
            let v = cell(&g, k, m, |r| r.info.greedy_moves);
            let cell = if v.is_empty() {
                "-".to_string()
            } else {
                format!("{} (n={})", fmt_ci(mean_ci(&v), 3), v.len())
            };
            let _ = write!(out, " {cell} |");
        }
        let opt = exact
            .get(&k)
            .map(|e| format!("{:.4}", e.greedy_moves))
            .unwrap_or("-".into());
        let _ = writeln!(out, " {opt} |");
    }
    let _ = writeln!(
        out,
        "\n### Table 3: computation time, seconds per run (paper: minutes per run)\n"
    );
    header(&mut out, "");
    for &k in &kinds {
        let _ = write!(out, "| {k} |");
        for &m in &methods {
            let v = cell(&g, k, m, |r| Some(r.result.wall_s));
            let p = paper(m, k).2;
            let ps = if p.is_nan() { "-".into() } else { format!("{p} min") };
            let _ = write!(out, " {:.1} s [{ps}] |", mean_ci(&v).0);
        }
        let _ = writeln!(out);
    }
    out.push_str(&timing_notes(records));
    out.push_str(&settings(&g, &kinds, &methods, records));
    out.push_str(&crate::claims::claims(&g, &kinds));
    out
}

/// The sum of run times, and how lockstep batches and exact evaluations
/// were charged.
fn timing_notes(records: &[Record]) -> String {
    let mut out = String::new();
    let total: f64 = records.iter().map(|r| r.result.wall_s).sum();
    let _ = writeln!(out, "\nSum of run times: {total:.0} s over {} runs.", records.len());
    if let Some(k) = records.iter().map(|r| r.info.lockstep).filter(|&k| k > 1).max() {
        let _ = writeln!(
            out,
            "Flat-SARSA runs were trained up to {k} at a time in one thread, in lockstep (`--lockstep`; results bit-identical to one at a time): each run is charged its batch's time over the batch size."
        );
    }
    let greedy: Vec<f64> = records.iter().filter_map(|r| r.info.greedy_s).collect();
    if !greedy.is_empty() {
        let _ = writeln!(
            out,
            "Exact greedy-policy evaluations (not in the run times): {:.1} s over the {} runs that timed them.",
            greedy.iter().sum::<f64>(),
            greedy.len()
        );
    }
    out
}

/// The settings of every method (per opponent kind where they differ).
fn settings(g: &crate::record::Groups, kinds: &[Opponents], methods: &[Method], records: &[Record]) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "\n### Settings\n");
    for &m in methods {
        // Thresholds are tuned per opponent kind: one entry per kind.
        let per_kind: Vec<(Opponents, String)> = kinds
            .iter()
            .filter_map(|&k| g.get(&(k, m)).map(|v| (k, v[0])))
            .map(|(k, r)| {
                let t = r
                    .result
                    .threshold
                    .map(|t| format!("threshold {t}"))
                    .unwrap_or_else(|| "flat table".into());
                let tau = r.result.tau.map(|t| format!(", tau {t}")).unwrap_or_default();
                let children = match (m, r.info.child_q) {
                    (Method::Sarsa, _) | (_, ChildQ::CopyParent) => String::new(),
                    (_, c) => format!(", children {}", c.name()),
                };
                (k, format!("{t}{tau}{children}"))
            })
            .collect();
        let text = if per_kind.windows(2).all(|w| w[0].1 == w[1].1) {
            per_kind.first().map(|p| p.1.clone())
        } else {
            Some(
                per_kind
                    .iter()
                    .map(|(k, t)| format!("{k} {t}"))
                    .collect::<Vec<_>>()
                    .join("; "),
            )
        };
        if let Some(text) = text {
            let _ = writeln!(out, "- {}: {text}", m.name().to_uppercase());
        }
    }
    let policies: BTreeSet<u32> = records.iter().map(|r| r.info.reevaluate_after).collect();
    let _ = writeln!(
        out,
        "- re-evaluation of full leaves: after {} new sample(s) (1 = the default rule: after every new sample)",
        policies.iter().map(|p| p.to_string()).collect::<Vec<_>>().join(" / ")
    );
    let children: BTreeSet<&str> = records
        .iter()
        .filter(|r| r.result.method != Method::Sarsa)
        .map(|r| r.info.child_q.name())
        .collect();
    let _ = writeln!(
        out,
        "- Q-values of a split's children: {} (copy = the default rule; `children mean` / `children zero` above mark the cells whose children start at their side's sample means / at zero)",
        children.into_iter().collect::<Vec<_>>().join(" / ")
    );
    out
}

#[cfg(test)]
mod tests {
    #[test]
    fn markdown_tables() {
        let t = super::markdown(&["a", "b"], &[vec!["1".into(), "2".into()]]);
        assert_eq!(t, "| a | b |\n|---|---|\n| 1 | 2 |\n");
    }
}
