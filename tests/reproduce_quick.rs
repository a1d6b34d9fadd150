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

/// Records without their wall times, sorted.
fn records(dir: &Path) -> Vec<serde_json::Value> {
    let mut v = Vec::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        let name = p.file_name().unwrap().to_str().unwrap().to_string();
        if name.starts_with("runs") && name.ends_with(".jsonl") {
            for line in std::fs::read_to_string(&p).unwrap().lines() {
                let mut r: serde_json::Value = serde_json::from_str(line).unwrap();
                r.as_object_mut().unwrap().remove("wall_s");
                v.push(r);
            }
        }
    }
    v.sort_by_key(|r| r.to_string());
    v
}

#[test]
fn quick_reproduction_is_deterministic_across_threads_and_shards() {
    let base = std::env::temp_dir().join(format!("utree-repro-{}", std::process::id()));
    let (a, b, c) = (base.join("a"), base.join("b"), base.join("c"));
    run(&a, &["--threads", "1"]);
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
