//! The benchmark against flat SARSA: same figures whatever the thread
//! count, runs paired by seed, the JSON summary's shape, bad settings, the
//! size-against-return picture and its reference policies.

use utree::split::Method;
use utree::train::RunConfig;
use utree_envs::classic::reference::{cartpole_tree, mountain_car_tree};
use utree_envs::classic::{CartPole, MountainCar};
use utree_envs::grid::{GridFootball, Opponents};
use utree_lab::compare::report::reference_point;
use utree_lab::compare::{compare, Comparison, GreedyFigure, Reference, Settings};

fn settings() -> Settings {
    let mut s = Settings::new(vec![Method::Sarsa, Method::Sands, Method::Smgr], vec![3, 1, 2]);
    s.eval_episodes = 5;
    s.eval_max_steps = 300;
    s.quiet = true;
    s
}

fn grid_compare(threads: usize, s: &Settings) -> Comparison {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| {
        compare(
            s,
            |_| Ok(GridFootball::with_opponents(Opponents::Static)),
            |m, seed| Ok(RunConfig::new(m, 300, seed)),
        )
        .unwrap()
    })
}

fn without_times(c: &Comparison) -> Vec<String> {
    c.runs
        .iter()
        .map(|r| {
            let mut r = r.clone();
            r.result.wall_s = 0.0;
            serde_json::to_string(&r).unwrap()
        })
        .collect()
}

#[test]
fn a_comparison_is_the_same_on_one_thread_and_two() {
    let s = settings();
    let one = grid_compare(1, &s);
    let two = grid_compare(2, &s);
    assert_eq!(without_times(&one), without_times(&two));
    assert_eq!(one.runs.len(), 9);
    // Method then seed order, as given.
    let order: Vec<(Method, u64)> = one.runs.iter().map(|r| (r.result.method, r.result.seed)).collect();
    assert_eq!(order[..3], [(Method::Sarsa, 3), (Method::Sarsa, 1), (Method::Sarsa, 2)]);
    assert!(one.runs.iter().all(|r| r.greedy.is_some_and(|g| g.episodes == 5)));
    assert!(one.runs.iter().all(|r| r.modes.len() == 4 && r.frozen_leaves.is_some()));
}

#[test]
fn paired_differences_match_seed_by_seed_and_the_json_has_its_keys() {
    let c = grid_compare(2, &settings());
    let sands = c.by_seed(Method::Sands, "success_rate");
    let sarsa = c.by_seed(Method::Sarsa, "success_rate");
    let diffs: Vec<f64> = sands
        .iter()
        .map(|&(s, v)| v - sarsa.iter().find(|x| x.0 == s).unwrap().1)
        .collect();
    let p = c.paired(Method::Sands, "success_rate").unwrap();
    assert_eq!(p.n, 3);
    assert!((p.mean - diffs.iter().sum::<f64>() / 3.0).abs() < 1e-12);
    assert_eq!(p.ahead, diffs.iter().filter(|&&d| d > 0.0).count());
    assert!(c.paired(Method::Sarsa, "success_rate").is_none());
    let j = c.json();
    for m in ["sarsa", "sands", "smgr"] {
        for k in ["goal_rate", "mean_steps", "leaves"] {
            assert!(j["methods"][m][k]["mean"].is_number(), "{m}.{k}: {}", j["methods"][m]);
            assert!(j["methods"][m][k].get("ci95").is_some());
        }
        assert!(j["methods"][m]["wall_s"].is_number());
    }
    assert_eq!(j["paired"]["sands-sarsa"]["n"], 3);
    assert!(j["paired"].get("sarsa-sarsa").is_none());
    assert!(c.table().contains("| SANDS |"));
}

#[test]
fn runs_are_written_as_they_finish_and_read_back() {
    let dir = std::env::temp_dir().join(format!("utree-lab-compare-{}", std::process::id()));
    let mut s = settings();
    s.methods = vec![Method::Sarsa, Method::Sands];
    s.seeds = vec![1, 2];
    s.runs_file = Some(dir.join("runs.jsonl"));
    let c = grid_compare(2, &s);
    let text = std::fs::read_to_string(dir.join("runs.jsonl")).unwrap();
    let back: Vec<utree_lab::compare::Run> = text.lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    assert_eq!(back, c.runs);
    assert!(!dir.join("runs.jsonl.partial").exists());
    c.plot(&dir.join("curves.svg")).unwrap();
    assert!(std::fs::read_to_string(dir.join("curves.svg"))
        .unwrap()
        .contains("<svg"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_settings_are_refused_before_any_run() {
    let mut s = settings();
    s.methods = vec![Method::Sands, Method::Sands];
    let err = compare(
        &s,
        |_| -> Result<GridFootball, String> { panic!("no env may be built") },
        |m, seed| Ok(RunConfig::new(m, 10, seed)),
    )
    .unwrap_err();
    assert!(err.contains("listed twice"), "{err}");
    s.methods = vec![Method::Sands];
    s.seeds = vec![];
    assert!(s.validate().unwrap_err().contains("seed"));
    s.seeds = vec![1];
    let err = compare(
        &s,
        |_| Ok(GridFootball::with_opponents(Opponents::Static)),
        |m, _| Ok(RunConfig::new(m, 10, 99)),
    )
    .unwrap_err();
    assert!(err.contains("seed 99"), "{err}");
}

#[test]
fn the_size_picture_names_every_method_and_reference() {
    let dir = std::env::temp_dir().join(format!("utree-lab-size-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let c = grid_compare(2, &settings());
    let refs = [
        Reference {
            label: "paper SANDS tree".into(),
            leaves: Some(491.0),
            value: -0.11,
        },
        Reference {
            label: "hand-made tree".into(),
            leaves: Some(12.0),
            value: 0.5,
        },
    ];
    let path = dir.join("size.svg");
    c.plot_size_return(&path, &refs, GreedyFigure::Return).unwrap();
    let svg = std::fs::read_to_string(&path).unwrap();
    for name in [
        "SARSA (visited cells)",
        "SANDS",
        "SMGR",
        "paper SANDS tree",
        "hand-made tree",
    ] {
        assert!(svg.contains(name), "{name} is named");
    }
    assert!(svg.contains("frozen greedy return"));
    // One dot per run, and each method's mean drawn twice (fill, ring).
    let dots = svg.matches("<circle").count();
    assert!(dots >= c.runs.len() + 2 * c.methods.len(), "{dots} circles");
    c.plot_size_return(&path, &[], GreedyFigure::SuccessRate).unwrap();
    let svg = std::fs::read_to_string(&path).unwrap();
    assert!(svg.contains("frozen greedy success rate") && !svg.contains("hand-made"));
    // A reference that cannot be drawn is refused.
    let mut bad = refs[1].clone();
    bad.leaves = Some(0.0);
    let err = c.plot_size_return(&path, &[bad], GreedyFigure::Return).unwrap_err();
    assert!(
        err.contains("`hand-made tree`") && err.contains("at least 1 leaf"),
        "{err}"
    );
    // The comparison's folder has its size picture too.
    c.write(&dir).unwrap();
    assert!(std::fs::read_to_string(dir.join("size.svg")).unwrap().contains("SMGR"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn references_without_a_size_are_level_lines_and_write_with_draws_them() {
    let dir = std::env::temp_dir().join(format!("utree-lab-refs-{}", std::process::id()));
    let c = grid_compare(2, &settings());
    let refs = [
        Reference {
            label: "a controller".into(),
            leaves: None,
            value: 0.25,
        },
        Reference {
            label: "a tree".into(),
            leaves: Some(3.0),
            value: -0.5,
        },
    ];
    c.write_with(&dir, &refs).unwrap();
    let svg = std::fs::read_to_string(dir.join("size.svg")).unwrap();
    assert!(svg.contains("a controller") && svg.contains("a tree"), "both are named");
    c.write(&dir).unwrap();
    let plain = std::fs::read_to_string(dir.join("size.svg")).unwrap();
    assert!(!plain.contains("a controller"));
    // The dashes of the level line are drawn segments of their own.
    assert!(svg.matches("<polyline").count() > plain.matches("<polyline").count() + 5);
    // Nothing is written when a reference cannot be drawn.
    let other = dir.join("refused");
    let mut bad = refs[0].clone();
    bad.value = f64::NAN;
    let err = c.write_with(&other, &[bad]).unwrap_err();
    assert!(err.contains("`a controller`") && err.contains("no leaves"), "{err}");
    assert!(!other.exists());
    let mut bad = refs[1].clone();
    bad.leaves = Some(f64::INFINITY);
    assert!(c.write_with(&other, &[bad]).is_err());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_reference_point_is_measured_on_the_evaluation_starts_of_every_seed() {
    let mut s = Settings::new(vec![Method::Sarsa], vec![1, 2, 3]);
    s.eval_episodes = 20;
    let r = reference_point(&s, &mut CartPole::new(), &cartpole_tree(), "tree", Some(4.0)).unwrap();
    assert_eq!((r.label.as_str(), r.leaves, r.value), ("tree", Some(4.0), 500.0));
    let car = |seeds: Vec<u64>| {
        let mut s = Settings::new(vec![Method::Sarsa], seeds);
        s.eval_episodes = 20;
        reference_point(&s, &mut MountainCar::new(), &mountain_car_tree(), "car", Some(2.0))
            .unwrap()
            .value
    };
    let (one, two, both) = (car(vec![1]), car(vec![2]), car(vec![1, 2]));
    assert!((-130.0..=-110.0).contains(&one), "{one}");
    assert_ne!(one, two, "each seed has its own starts");
    assert!((both - (one + two) / 2.0).abs() < 1e-9, "the mean over the seeds");
    // A step limit cuts every episode short of the flag: -1 per step.
    s.eval_max_steps = 10;
    let cut = reference_point(&s, &mut MountainCar::new(), &mountain_car_tree(), "car", None).unwrap();
    assert_eq!(cut.value, -10.0);
    // No episodes to measure on, a policy of another task.
    s.eval_episodes = 0;
    let err = reference_point(&s, &mut CartPole::new(), &cartpole_tree(), "tree", None).unwrap_err();
    assert!(
        err.contains("`tree`") && err.contains("no evaluation episodes"),
        "{err}"
    );
    s.eval_episodes = 5;
    let err = reference_point(&s, &mut MountainCar::new(), &cartpole_tree(), "tree", None).unwrap_err();
    assert!(err.contains("`tree`") && err.contains("does not fit"), "{err}");
}

/// The committed comparisons (written before runs carried a fingerprint)
/// still load, and their size picture draws.
#[test]
fn committed_comparisons_load_and_draw_their_size() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/classic");
    let dir = std::env::temp_dir().join(format!("utree-lab-committed-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for task in [
        "cartpole",
        "mountaincar",
        "acrobot",
        "cliffwalking",
        "frozenlake",
        "navigation",
    ] {
        let text = std::fs::read_to_string(root.join(task).join("runs.jsonl")).unwrap();
        let c = Comparison::from_runs(&text).unwrap();
        assert!(
            c.runs.iter().all(|r| r.fingerprint.is_some() && r.greedy.is_some()),
            "{task}"
        );
        let path = dir.join(format!("{task}.svg"));
        c.plot_size_return(&path, &[], GreedyFigure::Return).unwrap();
        assert!(std::fs::read_to_string(&path).unwrap().contains("SANDS"));
    }
    // Records of an older version, before fingerprints, load too.
    let text = std::fs::read_to_string(root.join("distractors-cartpole/k0/runs.jsonl")).unwrap();
    let c = Comparison::from_runs(&text).unwrap();
    assert!(!c.runs.is_empty() && c.runs.iter().all(|r| r.fingerprint.is_none() && r.greedy.is_some()));
    let _ = std::fs::remove_dir_all(&dir);
}
