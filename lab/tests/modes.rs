//! The act modes of a comparison: every final policy played in every
//! default mode on the greedy evaluation's starts, the best mode recorded,
//! the greedy figures as they were without the modes, the frozen leaves
//! beside the learned ones; the modes' table and summary; records written
//! before the modes load and, with the modes off, resume.

use std::path::Path;
use utree::env::Env;
use utree::policy::ActMode;
use utree::split::Method;
use utree::train::RunConfig;
use utree_envs::grid::{GridFootball, Opponents};
use utree_lab::compare::{compare, runs::fingerprint, Comparison, Run, Settings};

fn settings() -> Settings {
    let mut s = Settings::new(vec![Method::Sarsa, Method::Sands, Method::Smgr], vec![2, 1]);
    s.eval_episodes = 6;
    s.eval_max_steps = 300;
    s.quiet = true;
    s
}

fn grid(threads: usize, s: &Settings) -> Result<Comparison, String> {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| {
        compare(
            s,
            |_| Ok(GridFootball::with_opponents(Opponents::Static)),
            |m, seed| Ok(RunConfig::new(m, 300, seed)),
        )
    })
}

/// A run's record without its wall time.
fn timeless(r: &Run) -> String {
    let mut r = r.clone();
    r.result.wall_s = 0.0;
    serde_json::to_string(&r).unwrap()
}

/// The bits of a run's figures in one mode.
fn bits(success: f64, ret: f64, length: f64) -> [u64; 3] {
    [success.to_bits(), ret.to_bits(), length.to_bits()]
}

#[test]
fn every_run_records_every_mode_and_the_best_one() {
    let c = grid(2, &settings()).unwrap();
    assert_eq!(c.runs.len(), 6);
    for r in &c.runs {
        let who = format!("{} seed {}", r.result.method.name(), r.result.seed);
        let tau = match r.modes.get(1).map(|m| m.mode) {
            Some(ActMode::Softmax { tau }) => tau,
            other => panic!("{who}: the second mode is softmax, not {other:?}"),
        };
        assert!(tau.is_finite() && tau > 0.0, "{who}: {tau}");
        let modes: Vec<ActMode> = r.modes.iter().map(|m| m.mode).collect();
        assert_eq!(modes, ActMode::defaults(tau).unwrap(), "{who}");
        // The greedy mode plays the greedy block's episodes again.
        let g = r.greedy.unwrap();
        let m = r.modes[0];
        assert_eq!(
            bits(m.success_rate, m.mean_return, m.mean_length),
            bits(g.success_rate, g.mean_return, g.mean_length),
            "{who}"
        );
        // The best mode: the highest mean return, ties to the simpler mode.
        let best = r.best_mode.unwrap();
        let top = r.modes.iter().map(|m| m.mean_return).fold(f64::NEG_INFINITY, f64::max);
        let simplest = r
            .modes
            .iter()
            .filter(|m| m.mean_return == top)
            .min_by(|a, b| a.mode.simplicity().partial_cmp(&b.mode.simplicity()).unwrap())
            .unwrap();
        assert_eq!(best, simplest.mode, "{who}");
        // The frozen policy: a compacted tree, the table's visited cells.
        let frozen = r.frozen_leaves.unwrap();
        if r.result.method == Method::Sarsa {
            assert_eq!(frozen, r.result.leaves, "{who}");
        } else {
            assert!(
                frozen >= 1 && frozen <= r.result.leaves,
                "{who}: {frozen} of {}",
                r.result.leaves
            );
        }
    }
    // SARSA's temperature: a tenth of the largest absolute reward (the
    // grid football pays +1 and -1 for the goals, -0.01 for any other
    // step, and 300 episodes score some goal).
    for r in c.of(Method::Sarsa) {
        assert_eq!(r.modes[1].mode, ActMode::Softmax { tau: 0.1 }, "seed {}", r.result.seed);
    }
    // At least one stochastic mode scores differently from greedy.
    assert!(c
        .runs
        .iter()
        .any(|r| r.modes.iter().any(|m| m.mean_return != r.modes[0].mean_return)));
}

#[test]
fn the_modes_are_the_same_on_one_thread_and_two_and_run_after_run() {
    let s = settings();
    let one = grid(1, &s).unwrap();
    let two = grid(2, &s).unwrap();
    let again = grid(2, &s).unwrap();
    let records = |c: &Comparison| c.runs.iter().map(timeless).collect::<Vec<_>>();
    assert_eq!(records(&one), records(&two));
    assert_eq!(records(&two), records(&again));
    assert!(one.runs.iter().all(|r| r.modes.len() == 4 && r.best_mode.is_some()));
}

#[test]
fn without_the_modes_the_greedy_figures_are_the_same() {
    let with = grid(2, &settings()).unwrap();
    let mut s = settings();
    s.eval_modes = false;
    let without = grid(2, &s).unwrap();
    assert_eq!(with.runs.len(), without.runs.len());
    for (a, b) in with.runs.iter().zip(&without.runs) {
        assert!(b.modes.is_empty() && b.best_mode.is_none());
        assert_eq!(
            serde_json::to_string(&a.greedy).unwrap(),
            serde_json::to_string(&b.greedy).unwrap()
        );
        assert_eq!(a.frozen_leaves, b.frozen_leaves);
        let (mut ra, mut rb) = (a.result.clone(), b.result.clone());
        ra.wall_s = 0.0;
        rb.wall_s = 0.0;
        assert_eq!(ra, rb);
        assert_ne!(a.fingerprint, b.fingerprint, "the modes are part of the settings");
        let line = serde_json::to_string(b).unwrap();
        assert!(!line.contains("\"modes\"") && !line.contains("best_mode"), "{line}");
    }
    for key in ["greedy_return", "greedy_success_rate", "greedy_steps"] {
        for m in [Method::Sarsa, Method::Sands, Method::Smgr] {
            assert_eq!(with.by_seed(m, key), without.by_seed(m, key), "{key}");
        }
    }
    assert!(without
        .modes_table()
        .starts_with("no run was evaluated in the act modes"));
    assert!(without.json()["methods"]["sands"].get("modes").is_none());
}

#[test]
fn the_modes_table_and_summary_report_every_mode() {
    let c = grid(2, &settings()).unwrap();
    let t = c.modes_table();
    assert!(
        t.contains("| method | greedy | softmax | epsilon-soft:0.05 | epsilon-soft:0.1 | softmax tau | leaves / cells: learned / frozen |"),
        "{t}"
    );
    assert!(t.contains("6 episodes per mode"), "{t}");
    let j = c.json();
    for m in [Method::Sarsa, Method::Sands, Method::Smgr] {
        let name = m.name();
        let row = t
            .lines()
            .find(|l| l.starts_with(&format!("| {} |", name.to_uppercase())))
            .unwrap();
        // Every run is counted once among the modes' wins.
        let wins: usize = c.mode_columns().iter().map(|col| c.best_count(m, col).0).sum();
        assert_eq!(wins, 2, "{row}");
        assert!(row.contains("/2 |"), "{row}");
        let modes = &j["methods"][name]["modes"];
        for col in ["greedy", "softmax", "epsilon-soft:0.05", "epsilon-soft:0.1"] {
            assert_eq!(modes[col]["runs"], 2, "{name} {col}: {modes}");
            assert!(modes[col]["mean_return"]["mean"].is_number(), "{name} {col}");
            assert!(modes[col]["success_rate"]["ci95"].is_number(), "{name} {col}");
        }
        // The greedy mode's return is the greedy evaluation's.
        assert_eq!(modes["greedy"]["mean_return"], j["methods"][name]["greedy_return"]);
        assert!(j["methods"][name]["softmax_tau"]["mean"].as_f64().unwrap() > 0.0);
        assert!(j["methods"][name]["frozen_leaves"]["mean"].is_number());
    }
    assert!(c.table().contains("leaves / cells: learned / frozen"));
    let out = std::env::temp_dir().join(format!("utree-lab-modes-{}", std::process::id()));
    c.write(&out).unwrap();
    assert_eq!(std::fs::read_to_string(out.join("modes.md")).unwrap(), t);
    let _ = std::fs::remove_dir_all(&out);
}

/// A comparison's runs file, as written by the version before the modes
/// (no `frozen_leaves`, `modes` or `best_mode`): the classic suite's
/// CliffWalking runs as they were committed then.
const OLD_RUNS: &str = include_str!("data/cliffwalking-before-modes.jsonl");

#[test]
fn records_written_before_the_modes_load() {
    let c = Comparison::from_runs(OLD_RUNS).unwrap();
    assert_eq!(c.runs.len(), 15);
    assert!(c
        .runs
        .iter()
        .all(|r| r.modes.is_empty() && r.best_mode.is_none() && r.frozen_leaves.is_none() && r.greedy.is_some()));
    assert!(c.mode_columns().is_empty());
    assert!(c.modes_table().starts_with("no run was evaluated in the act modes"));
    let sarsa = c
        .table()
        .lines()
        .find(|l| l.starts_with("| SARSA |"))
        .unwrap()
        .to_string();
    assert!(sarsa.contains(" / - |"), "{sarsa}");
    let j = c.json();
    assert!(j["methods"]["sarsa"].get("modes").is_none());
    assert!(j["methods"]["sarsa"].get("frozen_leaves").is_none());
    assert!(j["methods"]["sarsa"]["greedy_return"]["mean"].is_number());
    // Read back and written again, an old record is the same line.
    let first = OLD_RUNS.lines().next().unwrap();
    let v: serde_json::Value = serde_json::from_str(first).unwrap();
    let again: serde_json::Value = serde_json::to_value(&c.runs[0]).unwrap();
    assert_eq!(again, v);
}

#[test]
fn without_the_modes_the_fingerprints_are_those_of_the_records_before_them() {
    let env = GridFootball::with_opponents(Opponents::Static);
    let mut s = Settings::new(vec![Method::Sarsa, Method::Sands], vec![1]);
    s.eval_modes = false;
    // The fingerprints of these settings' records without the modes (fixed
    // here, so that a change of the fingerprint, which makes old records
    // rerun, shows).
    let before = [(Method::Sarsa, "2f95843d4dc41364"), (Method::Sands, "317f83a31935a8a9")];
    for (m, fp) in before {
        let c = RunConfig::new(m, 300, 1);
        assert_eq!(fingerprint(&c, env.spec(), &s).unwrap(), fp, "{}", m.name());
        s.eval_modes = true;
        assert_ne!(fingerprint(&c, env.spec(), &s).unwrap(), fp, "{}", m.name());
        // No evaluation episodes: no modes either.
        s.eval_episodes = 0;
        let none = fingerprint(&c, env.spec(), &s).unwrap();
        s.eval_modes = false;
        assert_eq!(fingerprint(&c, env.spec(), &s).unwrap(), none);
        s.eval_episodes = 100;
    }
}

/// The runs file's records without the fields the modes added.
fn strip_modes(text: &str) -> String {
    text.lines()
        .map(|l| {
            let mut v: serde_json::Value = serde_json::from_str(l).unwrap();
            let o = v.as_object_mut().unwrap();
            for k in ["frozen_leaves", "modes", "best_mode"] {
                o.remove(k);
            }
            v.to_string() + "\n"
        })
        .collect()
}

#[test]
fn old_records_resume_without_the_modes_and_are_refused_with_them() {
    let out = std::env::temp_dir().join(format!("utree-lab-modes-resume-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let runs = out.join("runs.jsonl");
    let mut s = settings();
    s.methods = vec![Method::Sarsa, Method::Sands];
    s.eval_modes = false;
    s.runs_file = Some(runs.clone());
    grid(2, &s).unwrap();
    let old = strip_modes(&std::fs::read_to_string(&runs).unwrap());
    std::fs::write(&runs, &old).unwrap();
    // Without the modes, every old record is kept as it is: nothing runs
    // again (the wall times are the recorded ones).
    let resumed = grid(2, &s).unwrap();
    assert_eq!(std::fs::read_to_string(&runs).unwrap(), old);
    assert!(resumed
        .runs
        .iter()
        .all(|r| r.frozen_leaves.is_none() && r.modes.is_empty()));
    // With them, the records are not of these settings, and the error says why.
    s.eval_modes = true;
    let err = grid(2, &s).unwrap_err();
    assert!(err.contains("no act modes evaluated"), "{err}");
    assert!(err.contains("--fresh"), "{err}");
    assert_eq!(std::fs::read_to_string(&runs).unwrap(), old);
    // The other way round: records with the modes, settings without them.
    s.fresh = true;
    grid(2, &s).unwrap();
    s.fresh = false;
    s.eval_modes = false;
    let err = grid(2, &s).unwrap_err();
    assert!(err.contains("4 act modes evaluated, none wanted"), "{err}");
    let _ = std::fs::remove_dir_all(Path::new(&out));
}
