//! The physics job's TOML configuration: defaults, presets, errors that
//! name the key, and the round trip.

use utree_lab::api::Method;
use utree_lab::config::{PhysicsJob, PRESETS};

fn err(text: &str) -> String {
    PhysicsJob::from_toml(text, "test.toml").unwrap_err()
}

#[test]
fn an_unknown_key_is_refused_by_name() {
    let e = err("[learn]\ngama = 0.9\n");
    assert!(e.contains("gama") && e.contains("test.toml"), "{e}");
    let e = err("episode = 10\n");
    assert!(e.contains("episode"), "{e}");
    let e = err("[learn.epsilon]\nfloor = 0.1\n");
    assert!(e.contains("floor"), "{e}");
}

#[test]
fn a_bad_value_is_refused_by_name() {
    for (text, key) in [
        ("[learn]\ngamma = 1.5\n", "learn.gamma"),
        ("[learn]\nbins = 0\n", "learn.bins"),
        ("[learn.epsilon]\ndecay = 0\n", "learn.epsilon.decay"),
        ("[learn.sarsa_epsilon]\nstart = 2\n", "learn.sarsa_epsilon.start"),
        ("[learn.epsilon]\nhold = 1\n", "learn.epsilon.hold"),
        ("[learn.sarsa_epsilon]\nhold = 0.5\n", "learn.sarsa_epsilon.hold"),
        ("[eval]\neps = 2\n", "eval.eps"),
        ("[eval]\nrender_starts = 17\n", "eval.render_starts"),
        ("[env]\naccel = -1\n", "env.accel"),
        ("[learn]\nchild_q = \"parent\"\n", "learn.child_q"),
        ("[learn.thresholds]\nsands = -1\n", "learn.thresholds.sands"),
        ("methods = [\"sands\", \"sands\"]\n", "methods"),
        ("episodes = 0\n", "episodes"),
    ] {
        let e = err(text);
        assert!(e.contains(key), "{text}: {e}");
    }
    // Type errors and unknown names come from the TOML reader, with the line.
    let e = err("[learn]\ngamma = \"high\"\n");
    assert!(e.contains("gamma"), "{e}");
    let e = err("methods = [\"nope\"]\n");
    assert!(e.contains("nope") && e.contains("methods"), "{e}");
    let e = err("[env]\nobs = \"sideways\"\n");
    assert!(e.contains("obs"), "{e}");
}

#[test]
fn an_unknown_preset_lists_the_presets() {
    let e = PhysicsJob::preset("fast").unwrap_err();
    for (name, _) in PRESETS {
        assert!(e.contains(name), "{e}");
    }
    assert!(e.contains("fast"), "{e}");
}

#[test]
fn presets_load_and_spell_out_every_setting() {
    for (name, _) in PRESETS {
        PhysicsJob::preset(name).unwrap();
    }
    assert_eq!(PhysicsJob::preset("learn").unwrap(), PhysicsJob::default());
    assert_eq!(PhysicsJob::default().eval.render_starts, 4);
    let none = PhysicsJob::from_toml("[eval]\nrender_starts = 0\n", "none").unwrap();
    assert_eq!(none.eval.render_starts, 0);
    // The base configuration: both groups, the task's reward, one leaf.
    let p = PhysicsJob::preset("plain").unwrap();
    assert_eq!(
        (p.episodes, p.learn.gamma, p.learn.initial_bins, p.learn.sample_steps),
        (1500, Some(0.95), Some(0), Some(1))
    );
    assert!(p.learn.thresholds.is_empty());
    assert!(p.potential(&p.physics().unwrap()).unwrap().is_none());
    let d = PhysicsJob::default();
    assert!(d.potential(&d.physics().unwrap()).unwrap().is_some());
    let g = PhysicsJob::preset("grid-start").unwrap();
    assert_eq!(g.methods, vec![Method::Sands]);
    assert_eq!(
        (g.episodes, g.learn.initial_bins, g.learn.sample_steps),
        (30_000, Some(3), Some(10))
    );
    assert_eq!(g.learn.thresholds.get(&Method::Sands), Some(&0.001));
    let d = PhysicsJob::preset("discount").unwrap();
    assert_eq!(
        (d.episodes, d.learn.bins, d.learn.initial_bins),
        (8000, Some(6), Some(0))
    );
    assert_eq!(d.learn.epsilon.decay, Some(0.9993));
}

#[test]
fn a_job_round_trips_through_toml() {
    let mut job = PhysicsJob::preset("grid-start").unwrap();
    job.learn.max_leaves = Some(5000);
    job.learn.min_leaf_samples = Some(100);
    job.learn.tau.insert(Method::Smgr, 0.003);
    let text = job.to_toml();
    assert_eq!(PhysicsJob::from_toml(&text, "again").unwrap(), job);
    assert_eq!(
        PhysicsJob::from_toml(&PhysicsJob::default().to_toml(), "default").unwrap(),
        PhysicsJob::default()
    );
}

#[test]
fn the_run_config_follows_the_job() {
    let job = PhysicsJob::preset("grid-start").unwrap();
    let rc = job.run_config(Method::Sands, 7).unwrap();
    assert_eq!((rc.utree.gamma, rc.sarsa.gamma), (0.999, 0.999));
    assert_eq!(rc.threshold, Some(0.001));
    assert_eq!(rc.utree.min_leaf_samples, 240);
    assert_eq!(rc.utree.split.max_thresholds, Some(24));
    assert_eq!(rc.curve_every, 600);
    assert!(job.potential(&job.physics().unwrap()).unwrap().is_some());
}

/// The default job with every learner key written out.
const SPELLED_OUT: &str = r#"
episodes = 20000
[learn]
alpha = 0.1
gamma = 0.999
lambda = 0.0
bins = 3
capacity = 360
min_side = 3
max_thresholds = 24
reevaluate_after = 8
noise_permutations = 0
sample_steps = 10
child_q = "copy"
initial_bins = 3
sands_advantage = false

[learn.thresholds]
sands = 0.001

[learn.epsilon]
start = 0.2
decay = 0.99995
min = 0.0

[learn.sarsa_epsilon]
start = 1.0
decay = 0.99975
min = 0.005
"#;

#[test]
fn the_default_job_sets_only_what_differs_from_the_library() {
    let full = PhysicsJob::from_toml(SPELLED_OUT, "spelled out").unwrap();
    let job = PhysicsJob::default();
    for m in [Method::Sarsa, Method::Sands, Method::Smgr, Method::Cqi] {
        assert_eq!(job.run_config(m, 3).unwrap(), full.run_config(m, 3).unwrap(), "{m}");
    }
    // A file without a [learn] section runs the library's learner defaults.
    let bare = PhysicsJob::from_toml("episodes = 20000\n", "bare").unwrap();
    let rc = bare.run_config(Method::Sands, 3).unwrap();
    let mut lib = utree_lab::api::RunConfig::new(Method::Sands, 20_000, 3);
    lib.curve_every = 400;
    assert_eq!(rc, lib);
    // A partial schedule fills the rest from the library's.
    let half = PhysicsJob::from_toml("[learn.epsilon]\nstart = 0.5\n", "half").unwrap();
    let s = half.learn.epsilon.schedule(20_000);
    assert_eq!((s.start, s.decay, s.min), (0.5, 1.0 - 1.0 / 20_000.0, 0.0));
    // Flat SARSA's own schedule, key by key over the trees'.
    let own = PhysicsJob::from_toml(
        "[learn.epsilon]\nstart = 0.5\n[learn.sarsa_epsilon]\nstart = 1.0\nmin = 0.01\n",
        "own",
    )
    .unwrap();
    let (tree, table) = (
        own.run_config(Method::Sands, 1).unwrap(),
        own.run_config(Method::Sarsa, 1).unwrap(),
    );
    assert_eq!((tree.utree.epsilon.start, tree.sarsa.epsilon.start), (0.5, 1.0));
    assert_eq!(
        (table.sarsa.epsilon.min, table.sarsa.epsilon.decay),
        (0.01, 1.0 - 1.0 / 20_000.0)
    );
    assert_eq!(tree.utree.epsilon.min, 0.0);
    // Held exploration: the trees' key is flat SARSA's unless it sets its own.
    let held = PhysicsJob::from_toml("[learn.epsilon]\nhold = 2\n", "held").unwrap();
    let (tree, table) = (
        held.run_config(Method::Sands, 1).unwrap(),
        held.run_config(Method::Sarsa, 1).unwrap(),
    );
    assert_eq!(
        (tree.utree.epsilon.hold, table.sarsa.epsilon.hold),
        (Some(2.0), Some(2.0))
    );
    assert_eq!(own.learn.epsilon.schedule(100).hold, None);
}
