//! The reproduction harness in quick mode: it runs, writes its tables and
//! figure, and gives the same records whatever the thread count or sharding.

use std::path::{Path, PathBuf};
use std::process::Command;

fn example(name: &str) -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    exe.parent().unwrap().parent().unwrap().join("examples").join(name)
}

fn run(out: &Path, extra: &[&str]) {
    let mut args = vec![
        "--runs",
        "2",
        "--episodes",
        "400",
        "--opponents",
        "static,offender",
        "--methods",
        "sarsa,uks,sands",
        "--quiet",
        "--greedy-eval",
        "1",
    ];
    args.extend_from_slice(extra);
    let o = Command::new(example("reproduce"))
        .args(&args)
        .arg("--out")
        .arg(out)
        .output()
        .expect("the example is built by cargo test");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// Records without their timings (`wall_s`, `greedy_s`) and batching
/// (`lockstep`), sorted.
fn records(dir: &Path) -> Vec<serde_json::Value> {
    let mut v = Vec::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        let name = p.file_name().unwrap().to_str().unwrap().to_string();
        if name.starts_with("runs") && name.ends_with(".jsonl") {
            for line in std::fs::read_to_string(&p).unwrap().lines() {
                let mut r: serde_json::Value = serde_json::from_str(line).unwrap();
                let o = r.as_object_mut().unwrap();
                o.remove("wall_s");
                o.remove("greedy_s");
                o.remove("lockstep");
                v.push(r);
            }
        }
    }
    v.sort_by_key(|r| r.to_string());
    v
}

#[test]
fn quick_reproduction_is_deterministic_across_threads_shards_and_batches() {
    let base = std::env::temp_dir().join(format!("utree-repro-{}", std::process::id()));
    let (a, b, c) = (base.join("a"), base.join("b"), base.join("c"));
    // One thread, runs one at a time; two threads with the flat-SARSA runs
    // in lockstep pairs (the default batch is larger than 2 runs); shards
    // of one run per method and kind.
    run(&a, &["--threads", "1", "--lockstep", "1"]);
    run(&b, &["--threads", "2"]);
    run(&c, &["--shard", "0/2"]);
    run(&c, &["--shard", "1/2"]);
    run(&c, &["--merge"]);
    let ra = records(&a);
    assert_eq!(ra.len(), 2 * 3 * 2);
    assert_eq!(ra, records(&b));
    assert_eq!(ra, records(&c));
    for d in [&a, &c] {
        let t = std::fs::read_to_string(d.join("tables.md")).unwrap();
        assert!(t.contains("Table 1") && t.contains("Table 2") && t.contains("Table 3"));
        assert!(
            t.contains("11.5336"),
            "the exact eps-soft optimum of the static task is in the table"
        );
        let svg = std::fs::read_to_string(d.join("figure3.svg")).unwrap();
        assert!(svg.starts_with("<svg") && svg.contains("SANDS"));
    }
    let o = Command::new(example("reproduce"))
        .args(["--shard", "3/2"])
        .output()
        .unwrap();
    assert!(!o.status.success());
    let _ = std::fs::remove_dir_all(&base);
}

/// Tuning over child Q-value rules records the chosen rule per method, an
/// older two-field tuning.json still loads, and `--tuned` runs each method
/// with its chosen rule unless `--child-q` overrides it.
#[test]
fn tuned_child_rules_are_recorded_and_applied() {
    let base = std::env::temp_dir().join(format!("utree-tune-{}", std::process::id()));
    let (t, r, o) = (base.join("tune"), base.join("runs"), base.join("override"));
    let tune = Command::new(example("reproduce"))
        .args([
            "--tune",
            "--tune-runs",
            "1",
            "--episodes",
            "300",
            "--opponents",
            "static",
        ])
        .args([
            "--methods",
            "sarsa,uks",
            "--grid",
            "uks=0.6",
            "--tune-child-q",
            "copy,mean",
            "--quiet",
        ])
        .arg("--out")
        .arg(&t)
        .output()
        .unwrap();
    assert!(tune.status.success(), "{}", String::from_utf8_lossy(&tune.stderr));
    let md = std::fs::read_to_string(t.join("tuning.md")).unwrap();
    assert!(md.contains("| static | UKS | 0.6") && md.contains("| copy |") && md.contains("| mean |"));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(t.join("tuning.json")).unwrap()).unwrap();
    let uks = json["static"]["uks"].as_array().unwrap();
    assert_eq!(uks.len(), 3, "threshold, tau and the chosen child rule: {uks:?}");
    let rule = uks[2].as_str().unwrap().to_string();
    assert!(rule == "CopyParent" || rule == "SampleMean", "{rule}");
    // `--tune --merge` rebuilds the same choice from tuning.jsonl alone.
    let first = std::fs::read_to_string(t.join("tuning.json")).unwrap();
    let merged = Command::new(example("reproduce"))
        .args(["--tune", "--merge", "--quiet"])
        .arg("--out")
        .arg(&t)
        .output()
        .unwrap();
    assert!(merged.status.success(), "{}", String::from_utf8_lossy(&merged.stderr));
    assert_eq!(std::fs::read_to_string(t.join("tuning.json")).unwrap(), first);
    assert_eq!(std::fs::read_to_string(t.join("tuning.md")).unwrap(), md);
    // An older tuning.json without child rules still loads.
    let old = base.join("old.json");
    std::fs::write(&old, r#"{"static": {"uks": [0.6, null]}}"#).unwrap();
    let tuned = t.join("tuning.json");
    for (out, file, extra) in [(&r, &tuned, None), (&o, &old, Some("mean"))] {
        let mut c = Command::new(example("reproduce"));
        c.args([
            "--runs",
            "1",
            "--episodes",
            "300",
            "--opponents",
            "static",
            "--methods",
            "uks",
        ])
        .args(["--greedy-eval", "0", "--quiet", "--tuned"])
        .arg(file)
        .arg("--out")
        .arg(out);
        if let Some(e) = extra {
            c.args(["--child-q", e]);
        }
        let res = c.output().unwrap();
        assert!(res.status.success(), "{}", String::from_utf8_lossy(&res.stderr));
    }
    let got = |d: &Path| records(d)[0]["child_q"].as_str().unwrap().to_string();
    assert_eq!(got(&r), rule);
    assert_eq!(got(&o), "SampleMean");
    let _ = std::fs::remove_dir_all(&base);
}
