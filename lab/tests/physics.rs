//! The physics job through the lab's functions: a tree started from the
//! flat table's grid, and a run replayed from the configuration it wrote.

#[path = "../../tests/common/json.rs"]
mod json;

use json::numbers;
use utree_lab::api::Method;
use utree_lab::config::PhysicsJob;
use utree_lab::physics::run_job;

/// `initial_bins`: the tree starts as the flat table's grid (3 bins on each
/// of the 6 egocentric features: 729 leaves), and the JSON tells the grid's
/// splits from the learned ones.
#[test]
fn a_tree_started_from_the_grid_tells_its_splits_apart() {
    let text = "methods = [\"sands\"]\nepisodes = 6\n[env]\nobs = \"egocentric\"\nodometry = \"off\"\n\
                [learn]\ninitial_bins = 3\n[eval]\nepisodes = 1\n";
    let job = PhysicsJob::from_toml(text, "grid start").unwrap();
    let v = run_job(&job, true).unwrap().json(&[]).unwrap();
    let s = &v["methods"]["sands"];
    assert_eq!(s["grid_splits"], 728);
    assert!(s["leaves"].as_u64().unwrap() >= 729);
    let learned: u64 = s["splits"]
        .as_object()
        .unwrap()
        .values()
        .map(|c| c.as_u64().unwrap())
        .sum();
    assert_eq!(learned, s["process"]["splits"].as_u64().unwrap());
}

/// The configuration a job writes replays it: the same numbers.
#[test]
fn the_written_configuration_replays_the_run() {
    let out = std::env::temp_dir().join(format!("utree-lab-replay-{}", std::process::id()));
    std::fs::create_dir_all(&out).unwrap();
    let mut job = PhysicsJob::preset("discount").unwrap();
    job.episodes = 12;
    job.eval.episodes = 2;
    job.methods = vec![Method::Sarsa, Method::Sands];
    let first = run_job(&job, true).unwrap();
    first.write(&out).unwrap();
    let again = PhysicsJob::load(&out.join("config.toml")).unwrap();
    assert_eq!(again, job);
    let second = run_job(&again, true).unwrap();
    assert_eq!(numbers(first.json(&[]).unwrap()), numbers(second.json(&[]).unwrap()));
    for f in [
        "table.md",
        "curves.svg",
        "sands_tree.dot",
        "sands_tree.svg",
        "sands_rules.txt",
        "episode.svg",
    ] {
        assert!(out.join(f).exists(), "missing {f}");
    }
    let _ = std::fs::remove_dir_all(&out);
}
