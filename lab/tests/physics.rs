//! The physics job through the lab's functions: a tree started from the
//! flat table's grid, a run replayed from the configuration it wrote, the
//! pictured episodes in its outputs, and the act modes, each saved policy
//! recording its best.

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
    let twice = out.join("again");
    std::fs::create_dir_all(&twice).unwrap();
    second.write(&twice).unwrap();
    for m in ["sarsa", "sands"] {
        let picture = format!("{m}_episodes.svg");
        let read = |dir: &std::path::Path| std::fs::read(dir.join(&picture)).unwrap();
        assert_eq!(read(&out), read(&twice), "{picture} differs between the runs");
    }
    for f in [
        "table.md",
        "curves.svg",
        "sands_tree.dot",
        "sands_tree.svg",
        "sands_rules.txt",
        "sarsa_episodes.svg",
        "sands_episodes.svg",
    ] {
        assert!(out.join(f).exists(), "missing {f}");
    }
    let _ = std::fs::remove_dir_all(&out);
}

/// Every method's greedy episodes from the pictured starts: in the JSON,
/// the table, the printed lines and `<method>_episodes.svg`, with the same
/// starts for every method; none with `render_starts = 0`.
#[test]
fn the_pictured_episodes_are_reported_for_every_method() {
    let out = std::env::temp_dir().join(format!("utree-lab-pictured-{}", std::process::id()));
    std::fs::create_dir_all(&out).unwrap();
    let text = "methods = [\"sarsa\", \"sands\"]\nepisodes = 4\n[eval]\nepisodes = 1\nrender_starts = 3\n";
    let mut job = PhysicsJob::from_toml(text, "pictured").unwrap();
    let res = run_job(&job, true).unwrap();
    let v = res.json(&[]).unwrap();
    assert_eq!(v["render_starts"], 3);
    let lines = res.write(&out).unwrap().join("\n");
    let table = res.table();
    for o in &res.outcomes {
        let name = o.method.name();
        assert_eq!(o.pictured.len(), 3);
        let json = v["methods"][name]["pictured"].as_array().unwrap();
        for (e, j) in o.pictured.iter().zip(json) {
            assert_eq!(
                (j["outcome"].as_str(), j["steps"].as_u64()),
                (Some(e.ending.name()), Some(e.steps() as u64))
            );
        }
        let tally = utree_lab::physics::episodes::tally(&o.pictured);
        assert!(table.contains(&format!(" | {tally} | ")), "{table}");
        assert!(lines.contains(&tally), "{lines}");
        let svg = std::fs::read_to_string(out.join(format!("{name}_episodes.svg"))).unwrap();
        assert!(svg.contains(&format!(
            "{}, frozen greedy policy, vs static opponents, seed 1: {tally}",
            name.to_uppercase()
        )));
        for (i, e) in o.pictured.iter().enumerate() {
            assert!(svg.contains(&format!("start {}: {}", i + 1, e.outcome())));
        }
    }
    let (a, b) = (&res.outcomes[0].pictured, &res.outcomes[1].pictured);
    assert!(
        a.iter().zip(b).all(|(x, y)| x.frames[0] == y.frames[0]),
        "the same starts"
    );
    let _ = std::fs::remove_dir_all(&out);

    job.eval.render_starts = 0;
    std::fs::create_dir_all(&out).unwrap();
    let res = run_job(&job, true).unwrap();
    res.write(&out).unwrap();
    assert!(res.outcomes.iter().all(|o| o.pictured.is_empty()));
    assert!(!out.join("sands_episodes.svg").exists());
    let table = res.table();
    let row = table.lines().find(|l| l.starts_with("| SANDS |")).unwrap();
    assert_eq!(row.split(" | ").nth(6), Some("-"), "{row}");
    assert!(!table.contains("pictured starts of"), "{table}");
    let _ = std::fs::remove_dir_all(&out);
}

/// Every method's frozen policy in every default act mode on the greedy
/// evaluation's starts: in the JSON, the table and the console, and the
/// saved policy file recording the best mode, which loads with it.
#[test]
fn the_saved_policies_record_their_best_act_mode() {
    use utree_lab::api::{ActMode, Frozen, FrozenTree, Policy};
    let out = std::env::temp_dir().join(format!("utree-lab-modes-{}", std::process::id()));
    std::fs::create_dir_all(&out).unwrap();
    // The default job's learners, every one exploring as its flat SARSA.
    let text = "opponents = \"midfielder\"\nmethods = [\"sarsa\", \"sands\"]\nepisodes = 4\n[eval]\nepisodes = 3\n\
                render_starts = 0\n[learn]\ngamma = 0.999\nbins = 3\ninitial_bins = 3\nsample_steps = 10\n\
                reevaluate_after = 8\nmax_thresholds = 24\nthresholds = { sands = 0.001 }\n\
                [learn.epsilon]\nstart = 1.0\ndecay = 0.99975\nmin = 0.005\n";
    let job = PhysicsJob::from_toml(text, "modes").unwrap();
    let res = run_job(&job, true).unwrap();
    let v = res.json(&[]).unwrap();
    let lines = res.write(&out).unwrap().join("\n");
    let table = res.table();
    for o in &res.outcomes {
        let name = o.method.name();
        let tau = match o.modes[1].mode {
            ActMode::Softmax { tau } => tau,
            m => panic!("{name}: the second mode is softmax, not {m}"),
        };
        let modes: Vec<ActMode> = o.modes.iter().map(|m| m.mode).collect();
        assert_eq!(modes, ActMode::defaults(tau).unwrap(), "{name}");
        // The greedy mode plays the greedy evaluation again.
        let greedy = o.eval.unwrap()[0];
        assert_eq!(o.modes[0].eval, greedy, "{name}");
        let j = &v["methods"][name];
        assert_eq!(j["modes"][0]["goal_rate"], j["greedy"]["goal_rate"], "{name}");
        assert_eq!(j["modes"].as_array().unwrap().len(), 4);
        // The best: the highest mean return, ties to the simpler mode.
        let top = o.modes.iter().map(|m| m.mean_return).fold(f64::NEG_INFINITY, f64::max);
        let best = o
            .modes
            .iter()
            .filter(|m| m.mean_return == top)
            .min_by(|a, b| a.mode.simplicity().partial_cmp(&b.mode.simplicity()).unwrap())
            .unwrap()
            .mode;
        assert_eq!(o.best_mode, Some(best), "{name}");
        assert_eq!(j["best_mode"], serde_json::json!(best));
        assert_eq!(o.frozen.mode(), best);
        // The saved file loads recommending it, and acts in it.
        let saved = std::fs::read_to_string(out.join(format!("{name}_policy.json"))).unwrap();
        let loaded = Frozen::from_any_json(&saved).unwrap();
        assert_eq!(loaded, o.frozen, "{name}");
        assert_eq!(loaded.mode(), best, "{name}");
        let mut env = utree_envs::physics::PhysicsFootball::new(res.cfg).unwrap();
        let (mut rng, mut obs) = (utree_lab::api::rng_from_seed(7), Vec::new());
        utree_lab::api::Env::reset(&mut env, &mut rng, &mut obs);
        assert!(loaded.act_in_mode(&obs, &mut rng).unwrap() < loaded.spec().n_actions());
        if o.method == utree_lab::api::Method::Sands {
            let tree = FrozenTree::from_json(&saved).unwrap();
            assert_eq!(tree.mode(), best);
            assert_eq!(j["frozen_leaves"], tree.n_leaves());
            assert!(tree.learned_leaves() == o.res.leaves);
        }
        assert!(
            lines.contains(&format!("{} best act mode: {best} (mean return", name.to_uppercase())),
            "{lines}"
        );
        let row = table
            .lines()
            .filter(|l| l.starts_with(&format!("| {} |", name.to_uppercase())))
            .nth(1)
            .unwrap();
        assert!(row.ends_with(&format!(" {best} |")), "{row}");
    }
    assert!(
        table.contains("| method | greedy | softmax | epsilon-soft:0.05 | epsilon-soft:0.1 | best mode"),
        "{table}"
    );
    // On this job a mode other than greedy wins somewhere (flat SARSA's
    // softmax: after 4 episodes most of its cells tie, and it plays them at
    // random), so a saved file above records a mode of its own.
    assert!(
        res.outcomes.iter().any(|o| o.best_mode != Some(ActMode::Greedy)),
        "{table}"
    );
    let _ = std::fs::remove_dir_all(&out);

    // No evaluation: no modes, and the saved policy stays greedy.
    let text = "methods = [\"sands\"]\nepisodes = 2\n[eval]\nepisodes = 0\nrender_starts = 0\n";
    let res = run_job(&PhysicsJob::from_toml(text, "no evaluation").unwrap(), true).unwrap();
    let o = &res.outcomes[0];
    assert!(o.modes.is_empty() && o.best_mode.is_none());
    assert_eq!(o.frozen.mode(), ActMode::Greedy);
    assert!(res.modes_table().is_empty());
}
