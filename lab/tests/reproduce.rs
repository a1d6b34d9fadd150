//! The reproduction harness in quick mode: it runs, writes its tables and
//! figure, and gives the same records whatever the thread count, batching
//! or sharding; tuning records and applies the chosen child rules.

use indicatif::ProgressBar;
use std::collections::BTreeMap;
use std::path::Path;
use utree_envs::grid::Opponents;
use utree_lab::api::{ChildQ, Method};
use utree_lab::grid::{report, Sweep};
use utree_lab::record::{read_dir, Record};
use utree_lab::schedule::Shard;
use utree_lab::tune::{parse_grid, read_tuned, Tuned, Tuning};

fn sweep() -> Sweep {
    Sweep {
        runs: 2,
        episodes: 400,
        kinds: vec![Opponents::Static, Opponents::Offender],
        methods: vec![Method::Sarsa, Method::Uks, Method::Sands],
        thresholds: BTreeMap::new(),
        taus: BTreeMap::new(),
        tuned: Tuned::new(),
        seed: 2006,
        greedy_eval: 1,
        reevaluate_after: 1,
        child_q: None,
        lockstep: 6,
    }
}

fn in_pool<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(f)
}

/// Records as JSON without their timings (`wall_s`, `greedy_s`) and
/// batching (`lockstep`), sorted.
fn comparable(recs: &[Record]) -> Vec<String> {
    let mut v: Vec<String> = recs
        .iter()
        .map(|r| {
            let mut j = serde_json::to_value(r).unwrap();
            let o = j.as_object_mut().unwrap();
            for k in ["wall_s", "greedy_s", "lockstep"] {
                o.remove(k);
            }
            j.to_string()
        })
        .collect();
    v.sort();
    v
}

fn run(s: &Sweep, out: &Path, shard: Option<Shard>) -> Vec<Record> {
    std::fs::create_dir_all(out).unwrap();
    s.run(out, shard, false, &ProgressBar::hidden()).unwrap().0
}

#[test]
fn quick_reproduction_is_deterministic_across_threads_shards_and_batches() {
    let base = std::env::temp_dir().join(format!("utree-lab-repro-{}", std::process::id()));
    let (a, b, c) = (base.join("a"), base.join("b"), base.join("c"));
    // One thread, runs one at a time; two threads with the flat-SARSA runs
    // in lockstep; shards of one run per method and kind.
    let one = Sweep { lockstep: 1, ..sweep() };
    in_pool(1, || run(&one, &a, None));
    in_pool(2, || run(&sweep(), &b, None));
    for i in 0..2 {
        in_pool(2, || run(&sweep(), &c, Some(Shard { index: i, count: 2 })));
    }
    let ra = comparable(&read_dir(&a).unwrap());
    assert_eq!(ra.len(), 2 * 3 * 2);
    assert_eq!(ra, comparable(&read_dir(&b).unwrap()));
    assert_eq!(ra, comparable(&read_dir(&c).unwrap()));
    for d in [&a, &c] {
        let t = report(d).unwrap();
        assert_eq!(t, std::fs::read_to_string(d.join("tables.md")).unwrap());
        assert!(t.contains("Table 1") && t.contains("Table 2") && t.contains("Table 3"));
        assert!(
            t.contains("11.5336"),
            "the exact eps-soft optimum of the static task is in the table"
        );
        let svg = std::fs::read_to_string(d.join("figure3.svg")).unwrap();
        assert!(svg.starts_with("<svg") && svg.contains("SANDS"));
    }
    let _ = std::fs::remove_dir_all(&base);
}

/// A sweep interrupted after some runs resumes from its journal: the kept
/// runs are not run again, and the records are those of a whole sweep.
#[test]
fn an_interrupted_sweep_resumes_from_its_journal() {
    let base = std::env::temp_dir().join(format!("utree-lab-resume-{}", std::process::id()));
    let (whole, cut) = (base.join("whole"), base.join("cut"));
    let s = Sweep {
        runs: 1,
        episodes: 200,
        kinds: vec![Opponents::Static],
        methods: vec![Method::Sarsa, Method::Sands],
        greedy_eval: 0,
        ..sweep()
    };
    let all = run(&s, &whole, None);
    // The journal of a sweep stopped after its first run.
    std::fs::create_dir_all(&cut).unwrap();
    let mut first = all[0].clone();
    first.result.wall_s = -1.0;
    std::fs::write(cut.join("runs.jsonl.partial"), first.to_line().unwrap()).unwrap();
    let resumed = s.run(&cut, None, true, &ProgressBar::hidden()).unwrap().0;
    assert_eq!(comparable(&resumed), comparable(&all));
    assert!(
        resumed.iter().any(|r| r.result.wall_s == -1.0),
        "the kept run is not run again"
    );
    assert!(!cut.join("runs.jsonl.partial").exists());
    let _ = std::fs::remove_dir_all(&base);
}

/// Tuning over child Q-value rules records the chosen rule per method, an
/// older two-field tuning.json still loads, and tuned settings apply each
/// method's chosen rule unless a rule is given for all.
#[test]
fn tuned_child_rules_are_recorded_and_applied() {
    let t = std::env::temp_dir().join(format!("utree-lab-tune-{}", std::process::id()));
    std::fs::create_dir_all(&t).unwrap();
    let tuning = Tuning {
        episodes: 300,
        runs: 1,
        kinds: vec![Opponents::Static],
        methods: vec![Method::Sarsa, Method::Uks],
        grid: parse_grid("uks=0.6").unwrap(),
        children: vec![ChildQ::CopyParent, ChildQ::SampleMean],
        seed: 2006,
        stop_leaves: 30_000,
        stop_moves: 500.0,
        reevaluate_after: 1,
    };
    let recs = tuning.run(&t, &ProgressBar::hidden()).unwrap();
    let md = tuning.report(&t, &recs, Tuned::new()).unwrap();
    assert!(md.contains("| static | UKS | 0.6") && md.contains("| copy |") && md.contains("| mean |"));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(t.join("tuning.json")).unwrap()).unwrap();
    let uks = json["static"]["uks"].as_array().unwrap();
    assert_eq!(uks.len(), 3, "threshold, tau and the chosen child rule: {uks:?}");
    let rule: ChildQ = serde_json::from_value(uks[2].clone()).unwrap();
    // The report rebuilds the same choice from tuning.jsonl alone.
    let first = std::fs::read_to_string(t.join("tuning.json")).unwrap();
    let again = tuning.report(&t, &Tuning::read(&t).unwrap(), Tuned::new()).unwrap();
    assert_eq!(again, md);
    assert_eq!(std::fs::read_to_string(t.join("tuning.json")).unwrap(), first);
    // An older tuning.json without child rules still loads.
    let old = t.join("old.json");
    std::fs::write(&old, r#"{"static": {"uks": [0.6, null]}}"#).unwrap();
    let job = (Method::Uks, Opponents::Static, 0);
    let with = |tuned: Tuned, child_q| Sweep {
        tuned,
        child_q,
        ..sweep()
    };
    let cfg = with(read_tuned(&t.join("tuning.json")).unwrap(), None).run_config(job);
    assert_eq!((cfg.utree.extensions.child_q, cfg.threshold), (rule, Some(0.6)));
    let cfg = with(read_tuned(&old).unwrap(), Some(ChildQ::SampleMean)).run_config(job);
    assert_eq!(
        (cfg.utree.extensions.child_q, cfg.threshold),
        (ChildQ::SampleMean, Some(0.6))
    );
    let _ = std::fs::remove_dir_all(&t);
}

/// The reproduce binary's smoke test: a tiny sweep writes its tables, and a
/// bad shard is refused.
#[test]
fn reproduce_binary_quick_mode() {
    let out = std::env::temp_dir().join(format!("utree-lab-bin-{}", std::process::id()));
    let exe = env!("CARGO_BIN_EXE_reproduce");
    let o = std::process::Command::new(exe)
        .args(["--runs", "1", "--episodes", "200", "--opponents", "static"])
        .args(["--methods", "sarsa,sands", "--greedy-eval", "0", "--quiet", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stdout).contains("### Table 1"));
    assert!(out.join("tables.md").exists() && out.join("figure3.svg").exists());
    let o = std::process::Command::new(exe)
        .args(["--shard", "3/2"])
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("need 0 <= i < n"));
    let _ = std::fs::remove_dir_all(&out);
}
