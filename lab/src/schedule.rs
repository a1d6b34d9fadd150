//! Jobs over the rayon pool, longest first; shards of a sweep; and the
//! journal that keeps every finished run on disk as it comes.

use rayon::prelude::*;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

/// Run `f` on every job on the rayon pool, longest expected job first (each
/// worker takes the next job from a shared queue). Results come back in the
/// jobs' order; they do not depend on the schedule when every job has its
/// own seed.
pub fn longest_first<J: Sync, R: Send>(jobs: &[J], cost: impl Fn(&J) -> f64, f: impl Fn(&J) -> R + Sync) -> Vec<R> {
    let mut order: Vec<usize> = (0..jobs.len()).collect();
    order.sort_by(|&a, &b| cost(&jobs[b]).total_cmp(&cost(&jobs[a])).then(a.cmp(&b)));
    let next = AtomicUsize::new(0);
    let out: Vec<Mutex<Option<R>>> = jobs.iter().map(|_| Mutex::new(None)).collect();
    (0..rayon::current_num_threads()).into_par_iter().for_each(|_| loop {
        let i = next.fetch_add(1, Ordering::Relaxed);
        let Some(&j) = order.get(i) else { break };
        let r = f(&jobs[j]);
        *out[j].lock().unwrap_or_else(|e| e.into_inner()) = Some(r);
    });
    out.into_iter()
        .map(|m| {
            m.into_inner()
                .unwrap_or_else(|e| e.into_inner())
                .expect("every job ran")
        })
        .collect()
}

/// The slice `index` of `count` of a sweep: the jobs whose position is
/// `index` modulo `count`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// This shard, `0..count`.
    pub index: usize,
    /// Number of shards.
    pub count: usize,
}

impl std::str::FromStr for Shard {
    type Err = String;
    /// `i/n`, `0 <= i < n`.
    fn from_str(s: &str) -> Result<Self, String> {
        let (i, n) = s.split_once('/').ok_or("--shard takes i/n, e.g. 0/4")?;
        let parse = |x: &str| x.trim().parse::<usize>().map_err(|e| format!("--shard {s}: {e}"));
        let (index, count) = (parse(i)?, parse(n)?);
        if count == 0 || index >= count {
            return Err(format!("--shard {s}: need 0 <= i < n"));
        }
        Ok(Shard { index, count })
    }
}

impl Shard {
    /// The jobs of this shard (all of them for `None`).
    pub fn select<J>(shard: Option<Shard>, jobs: Vec<J>) -> Vec<J> {
        jobs.into_iter()
            .enumerate()
            .filter(|(i, _)| shard.is_none_or(|s| i % s.count == s.index))
            .map(|(_, j)| j)
            .collect()
    }

    /// The records file of a shard: `runs.jsonl`, or `runs-i-of-n.jsonl`.
    pub fn file_name(shard: Option<Shard>) -> String {
        match shard {
            Some(s) => format!("runs-{}-of-{}.jsonl", s.index, s.count),
            None => "runs.jsonl".to_string(),
        }
    }
}

/// Finished runs appended to `<file>.partial` as they come, each line
/// flushed at once, so that an interrupted sweep keeps its work.
pub struct Journal {
    path: PathBuf,
    file: Mutex<std::fs::File>,
}

impl Journal {
    /// The journal of the records file `target`. With `resume`, the lines
    /// an earlier, interrupted sweep left are kept and returned; otherwise
    /// they are discarded.
    pub fn open(target: &Path, resume: bool) -> Result<(Journal, Vec<String>), String> {
        let mut name = target.file_name().unwrap_or_default().to_os_string();
        name.push(".partial");
        let path = target.with_file_name(name);
        let mut kept = Vec::new();
        if resume {
            if let Ok(text) = std::fs::read_to_string(&path) {
                kept = text.lines().map(str::to_string).collect();
            }
        } else {
            let _ = std::fs::remove_file(&path);
        }
        let file = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(&path)
            .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
        Ok((
            Journal {
                path,
                file: Mutex::new(file),
            },
            kept,
        ))
    }

    /// Append one line (it must end with a newline) and flush it.
    pub fn append(&self, line: &str) -> Result<(), String> {
        let mut f = self.file.lock().map_err(|_| "a worker panicked".to_string())?;
        f.write_all(line.as_bytes()).map_err(|e| e.to_string())?;
        f.flush().map_err(|e| e.to_string())
    }

    /// The sweep finished and its records are written: drop the journal.
    pub fn finish(self) {
        let _ = std::fs::remove_file(&self.path);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn longest_first_keeps_the_jobs_order() {
        let jobs: Vec<u64> = (0..20).collect();
        let out = longest_first(&jobs, |&j| (j % 7) as f64, |&j| j * 2);
        assert_eq!(out, jobs.iter().map(|j| j * 2).collect::<Vec<_>>());
    }

    #[test]
    fn shards_split_the_jobs() {
        let s: Shard = "1/3".parse().unwrap();
        assert_eq!(Shard::select(Some(s), (0..7).collect()), vec![1, 4]);
        assert_eq!(Shard::file_name(Some(s)), "runs-1-of-3.jsonl");
        assert!("3/2".parse::<Shard>().is_err());
        assert!("x".parse::<Shard>().is_err());
    }

    #[test]
    fn the_journal_keeps_lines_for_resume() {
        let dir = std::env::temp_dir().join(format!("utree-lab-journal-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let target = dir.join("runs.jsonl");
        let (j, kept) = Journal::open(&target, false).unwrap();
        assert!(kept.is_empty());
        j.append("a\n").unwrap();
        drop(j);
        let (j, kept) = Journal::open(&target, true).unwrap();
        assert_eq!(kept, vec!["a"]);
        j.finish();
        assert!(!dir.join("runs.jsonl.partial").exists());
        let _ = std::fs::remove_dir_all(&dir);
    }
}
