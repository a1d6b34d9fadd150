//! The run record of the grid-football harness: one JSON line per run, the
//! library's [`RunResult`] flattened, plus what the harness adds (opponent
//! kind, run index, exact greedy evaluation, batching).

use crate::api::{ChildQ, Method, RunResult};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use utree_envs::grid::Opponents;

/// One run's record: a JSON line.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(try_from = "serde_json::Value")]
pub struct Record {
    /// The library's figures of the run.
    #[serde(flatten)]
    pub result: RunResult,
    /// What the harness adds.
    #[serde(flatten)]
    pub info: RunInfo,
}

/// The harness's own fields of a [`Record`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunInfo {
    /// Opponent kind.
    pub opponents: Opponents,
    /// Run index within its method and opponent kind.
    pub run: usize,
    /// Exact expected moves of the final greedy policy (capped at 1000).
    pub greedy_moves: Option<f64>,
    /// Seconds spent on that exact evaluation (not in `wall_s`).
    #[serde(default)]
    pub greedy_s: Option<f64>,
    /// Re-evaluation policy (`--reevaluate-after`; 1 = the paper's rule).
    #[serde(default = "one")]
    pub reevaluate_after: u32,
    /// Q-values of a split's children (`--child-q`; copy = the paper's).
    #[serde(default)]
    pub child_q: ChildQ,
    /// Runs trained together in lockstep in one thread (`--lockstep`; 1 =
    /// alone). `wall_s` is then the batch's time over this number.
    #[serde(default = "one")]
    pub lockstep: u32,
}

fn one() -> u32 {
    1
}

impl Record {
    /// The record of run `run` against `opponents`, with the settings in
    /// `result` and the re-evaluation policy and child rule given.
    pub fn new(opponents: Opponents, run: usize, result: RunResult, reevaluate_after: u32, child_q: ChildQ) -> Self {
        Record {
            result,
            info: RunInfo {
                opponents,
                run,
                greedy_moves: None,
                greedy_s: None,
                reevaluate_after,
                child_q,
                lockstep: 1,
            },
        }
    }

    /// The job this record is a run of: (opponents, method, run index).
    pub fn key(&self) -> (Opponents, Method, usize) {
        (self.info.opponents, self.result.method, self.info.run)
    }

    /// One JSON line (with its newline).
    pub fn to_line(&self) -> serde_json::Result<String> {
        Ok(serde_json::to_string(self)? + "\n")
    }
}

/// Records written before the library's result carried its environment
/// name and curve interval: fill both in from the record itself.
fn fill_legacy(v: &mut serde_json::Value) {
    let Some(o) = v.as_object_mut() else { return };
    if !o.contains_key("env") {
        if let Some(k) = o.get("opponents").and_then(|k| k.as_str()) {
            let name = format!("grid-football-{k}");
            o.insert("env".into(), name.into());
        }
    }
    if !o.contains_key("curve_every") {
        let episodes = o.get("episodes").and_then(|e| e.as_u64()).unwrap_or(0);
        let points = o
            .get("moves_curve")
            .and_then(|c| c.as_array())
            .map_or(0, |c| c.len() as u64);
        let every = episodes.checked_div(points).map_or(1000, |e| e.max(1));
        o.insert("curve_every".into(), every.into());
    }
}

impl TryFrom<serde_json::Value> for Record {
    type Error = serde_json::Error;
    fn try_from(mut v: serde_json::Value) -> Result<Self, Self::Error> {
        fill_legacy(&mut v);
        Ok(Record {
            result: RunResult::deserialize(&v)?,
            info: RunInfo::deserialize(&v)?,
        })
    }
}

/// The records of a JSON-lines text (`what` names it in errors).
pub fn parse_lines(text: &str, what: &str) -> Result<Vec<Record>, String> {
    text.lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, l)| serde_json::from_str(l).map_err(|e| format!("{what}: line {}: not a run record: {e}", i + 1)))
        .collect()
}

/// The records as JSON lines.
pub fn to_lines(records: &[Record]) -> serde_json::Result<String> {
    let mut text = String::new();
    for r in records {
        text.push_str(&r.to_line()?);
    }
    Ok(text)
}

/// Every record of the `runs*.jsonl` files in `dir` (shards included), one
/// per job, sorted by (opponents, method, run).
pub fn read_dir(dir: &Path) -> Result<Vec<Record>, Box<dyn std::error::Error>> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| n.starts_with("runs") && n.ends_with(".jsonl"))
        })
        .collect();
    files.sort();
    let mut recs = Vec::new();
    for f in &files {
        recs.extend(parse_lines(&std::fs::read_to_string(f)?, &f.display().to_string())?);
    }
    if recs.is_empty() {
        return Err(format!("no runs*.jsonl records in {}; run without --merge first", dir.display()).into());
    }
    // Shards may overlap if a sweep was re-run: keep one record per job.
    sort_dedup(&mut recs);
    Ok(recs)
}

/// Sort by (opponents, method, run) and keep the first record of each job.
pub fn sort_dedup(recs: &mut Vec<Record>) {
    recs.sort_by_key(Record::key);
    recs.dedup_by(|a, b| a.key() == b.key());
}

/// Records grouped by (opponents, method).
pub type Groups<'a> = BTreeMap<(Opponents, Method), Vec<&'a Record>>;

/// Group records by (opponents, method).
pub fn group(records: &[Record]) -> Groups<'_> {
    let mut g: Groups = BTreeMap::new();
    for r in records {
        g.entry((r.info.opponents, r.result.method)).or_default().push(r);
    }
    g
}

/// The values `f` gives for the runs of one (opponents, method) cell.
pub fn cell(g: &Groups, k: Opponents, m: Method, f: impl Fn(&Record) -> Option<f64>) -> Vec<f64> {
    g.get(&(k, m))
        .map(|v| v.iter().filter_map(|r| f(r)).collect())
        .unwrap_or_default()
}

/// The mean of `f` over the runs of one (opponents, method) cell.
pub fn mean_of(g: &Groups, k: Opponents, m: Method, f: impl Fn(&Record) -> f64) -> Option<f64> {
    g.get(&(k, m))
        .map(|v| v.iter().map(|r| f(r)).sum::<f64>() / v.len() as f64)
}

/// The process's peak resident memory so far, in MB (`VmHWM` of
/// `/proc/self/status`); `None` where the system does not report it.
pub fn peak_rss_mb() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The committed reproductions (written before the result carried its
    /// environment name and curve interval) still load.
    #[test]
    fn committed_runs_load() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/results");
        for dir in ["tuned", "reeval12"] {
            let recs = read_dir(&root.join(dir)).unwrap();
            assert_eq!(recs.len(), 630, "{dir}");
            let r = &recs[0];
            assert_eq!(r.result.curve_every, 1000);
            assert!(r.result.env.starts_with("grid-football-"));
            assert!(recs.iter().any(|r| r.info.greedy_moves.is_some()));
        }
    }

    #[test]
    fn a_record_round_trips() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/results/tuned/runs.jsonl");
        let text = std::fs::read_to_string(root).unwrap();
        let recs = parse_lines(text.lines().next().unwrap(), "first line").unwrap();
        let again = parse_lines(&to_lines(&recs).unwrap(), "again").unwrap();
        assert_eq!(recs[0].result, again[0].result);
        assert_eq!(recs[0].info, again[0].info);
    }
}
