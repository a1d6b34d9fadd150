//! End-to-end learning behaviour: determinism, save/load, checks on what an
//! environment returns, parameter validation, and the examples' quick modes.

use utree::prelude::*;
use utree::train::experiment::{run, RunConfig};
use utree::train::run_greedy_episode;
use utree_envs::grid::{GridFootball, Opponents};

fn sands_agent(env: &GridFootball, threshold: f64) -> UTree<Sands, UnbiasedStore> {
    let p = UTreeParams::new().threshold(threshold).check().unwrap();
    UTree::new(env.spec(), p, Sands::new(0.1).unwrap()).unwrap()
}

#[test]
fn same_seed_gives_bit_identical_runs() {
    let run = |seed| {
        let mut env = GridFootball::with_opponents(Opponents::Midfielder);
        let mut a = sands_agent(&env, 0.01);
        let log = train(&mut env, &mut a, 1500, seed, 100, |_, _, _| {}).unwrap();
        (log, a.to_json().unwrap())
    };
    let (l1, t1) = run(7);
    let (l2, t2) = run(7);
    assert_eq!(l1, l2);
    assert_eq!(t1, t2);
    let (l3, _) = run(8);
    assert_ne!(l1.lengths, l3.lengths);
}

#[test]
fn sands_learns_the_static_task_and_splits() {
    let mut env = GridFootball::with_opponents(Opponents::Static);
    let mut a = sands_agent(&env, 0.01);
    let log = train(&mut env, &mut a, 15_000, 1, 1000, |_, _, _| {}).unwrap();
    assert!(a.tree().n_leaves() > 20, "{} leaves", a.tree().n_leaves());
    // Random play takes hundreds of moves; the optimum is 11.5.
    assert!(log.mean_length_last(0.1) < 30.0, "{}", log.mean_length_last(0.1));
    a.tree().check_invariants().unwrap();
}

/// The re-evaluation policy: a leaf is evaluated only once it gained
/// `reevaluate_after` samples since its last evaluation. Evaluations drop,
/// the tree still learns, and every leaf's fresh count stays below the
/// trigger after a processing phase (or the leaf is too small to evaluate).
#[test]
fn reevaluate_after_skips_evaluations_of_leaves_with_few_new_samples() {
    let run = |r: u32| {
        let mut env = GridFootball::with_opponents(Opponents::Static);
        let p = UTreeParams::new().threshold(0.01).reevaluate_after(r).check().unwrap();
        let mut a = UTree::<_, UnbiasedStore>::new(env.spec(), p, Sands::new(0.1).unwrap()).unwrap();
        let log = train(&mut env, &mut a, 15_000, 1, 1000, |_, _, _| {}).unwrap();
        for l in 0..a.tree().n_leaves() as u32 {
            let leaf = a.tree().leaf(l);
            assert!(
                leaf.fresh < r || leaf.samples.len() < 240,
                "leaf {l}: {} fresh",
                leaf.fresh
            );
        }
        a.tree().check_invariants().unwrap();
        (
            a.process_stats().evaluations,
            log.mean_length_last(0.1),
            a.tree().n_leaves(),
        )
    };
    let (e1, m1, _) = run(1);
    let (e12, m12, leaves12) = run(12);
    assert!(e12 * 4 < e1, "evaluations {e12} vs {e1}");
    assert!(leaves12 > 20, "{leaves12} leaves");
    assert!(m1 < 30.0 && m12 < 30.0, "moves {m1} / {m12}");
}

/// A leaf cap: the tree grows to exactly the cap (an uncapped tree grows
/// past it on the same run), then stops evaluating leaves, and keeps
/// learning its Q-values.
#[test]
fn max_leaves_caps_the_tree_and_stops_its_evaluations() {
    let run = |cap: Option<usize>, episodes: usize| {
        let mut env = GridFootball::with_opponents(Opponents::Static);
        let p = UTreeParams::new().threshold(0.01).max_leaves(cap).check().unwrap();
        let mut a = UTree::<_, UnbiasedStore>::new(env.spec(), p, Sands::new(0.1).unwrap()).unwrap();
        train(&mut env, &mut a, episodes, 1, 1000, |_, _, _| {}).unwrap();
        a.tree().check_invariants().unwrap();
        a
    };
    let free = run(None, 5_000);
    assert!(free.tree().n_leaves() > 30, "{} leaves", free.tree().n_leaves());
    let capped = run(Some(12), 5_000);
    assert_eq!(capped.tree().n_leaves(), 12);
    // Once full, a longer run makes no further evaluations.
    let capped_longer = run(Some(12), 5_500);
    assert_eq!(capped_longer.tree().n_leaves(), 12);
    assert_eq!(
        capped_longer.process_stats().evaluations,
        capped.process_stats().evaluations,
        "a full tree is not evaluated"
    );
    assert_ne!(
        capped_longer.to_json().unwrap(),
        capped.to_json().unwrap(),
        "the Q-values keep learning"
    );
}

#[test]
fn frozen_episodes_are_greedy_at_epsilon_zero_and_explore_above() {
    let mut env = GridFootball::with_opponents(Opponents::Static);
    let mut a = sands_agent(&env, 0.01);
    train(&mut env, &mut a, 3000, 5, 100, |_, _, _| {}).unwrap();
    let untrained = sands_agent(&env, 0.01);
    let frozen_of = |agent: &UTree<Sands, UnbiasedStore>, eps: f64, env: &mut GridFootball| {
        let (mut rng, mut act) = (rng_from_seed(1), rng_from_seed(2));
        let mut buf = utree::train::Buffers::default();
        (0..20)
            .map(|_| {
                utree::train::run_frozen_episode(env, agent, eps, &mut rng, &mut act, &mut buf, 500)
                    .unwrap()
                    .length
            })
            .collect::<Vec<_>>()
    };
    let frozen = |eps: f64, env: &mut GridFootball| frozen_of(&a, eps, env);
    let mut rng = rng_from_seed(1);
    let mut buf = utree::train::Buffers::default();
    let greedy: Vec<u32> = (0..20)
        .map(|_| {
            run_greedy_episode(&mut env, &a, &mut rng, &mut buf, 500)
                .unwrap()
                .length
        })
        .collect();
    assert_eq!(frozen(0.0, &mut env), greedy);
    // At rate 1 every action is random: reproducible, not the greedy
    // policy's episodes, and the same whatever the agent.
    let random = frozen(1.0, &mut env);
    assert_eq!(random, frozen(1.0, &mut env));
    assert_ne!(random, greedy);
    assert_eq!(random, frozen_of(&untrained, 1.0, &mut env));
    assert_ne!(frozen(0.2, &mut env), greedy);
    let (mut r1, mut r2) = (rng_from_seed(1), rng_from_seed(2));
    let e = utree::train::run_frozen_episode(&mut env, &a, 1.5, &mut r1, &mut r2, &mut buf, 10).unwrap_err();
    assert!(e.to_string().contains("epsilon"), "{e}");
}

#[test]
fn flat_sarsa_learns_the_static_task() {
    let mut env = GridFootball::with_opponents(Opponents::Static);
    let mut a = Sarsa::new(env.spec(), SarsaParams::new().check().unwrap()).unwrap();
    let log = train(&mut env, &mut a, 20_000, 1, 1000, |_, _, _| {}).unwrap();
    assert_eq!(a.table_cells(), 2450);
    assert!(log.mean_length_last(0.1) < 20.0, "{}", log.mean_length_last(0.1));
    // The visited states are the reachable ones.
    assert_eq!(a.visited(), 1122);
}

#[test]
fn tree_survives_save_and_load() {
    let mut env = GridFootball::with_opponents(Opponents::Offender);
    let mut a = sands_agent(&env, 0.01);
    train(&mut env, &mut a, 2000, 5, 100, |_, _, _| {}).unwrap();
    let json = a.to_json().unwrap();
    let b: UTree<Sands, UnbiasedStore> = UTree::from_json(&json).unwrap();
    assert_eq!(a.stats(), b.stats());
    // The loaded tree plays the same greedy episodes.
    let play = |agent: &UTree<Sands, UnbiasedStore>| {
        let mut rng = rng_from_seed(1);
        let mut buf = utree::train::Buffers::default();
        let mut env = GridFootball::with_opponents(Opponents::Offender);
        (0..20)
            .map(|_| {
                run_greedy_episode(&mut env, agent, &mut rng, &mut buf, 200)
                    .unwrap()
                    .length
            })
            .collect::<Vec<_>>()
    };
    assert_eq!(play(&a), play(&b));
    // Same greedy action everywhere the tree was trained.
    for leaf in b.tree().leaves() {
        for i in 0..leaf.samples.len() {
            let o = &leaf.samples.obs(b.tree().coder(), i);
            assert_eq!(a.greedy_action(o), b.greedy_action(o));
        }
    }
    let mut v: serde_json::Value = serde_json::from_str(&json).unwrap();
    v["format"] = serde_json::json!(99);
    let bad = v.to_string();
    let e = UTree::<Sands, UnbiasedStore>::from_json(&bad).unwrap_err();
    assert!(e.to_string().contains("format 99"), "{e}");
    assert!(UTree::<Sands, UnbiasedStore>::from_json("{}").is_err());
    // A split whose children are not side by side is a corrupt save (the
    // lookup links need `right = left + 1`), not a silent mis-lookup.
    let mut v: serde_json::Value = serde_json::from_str(&json).unwrap();
    let root = &mut v["model"]["tree"]["nodes"][0]["Split"];
    root["right"] = root["left"].clone();
    let e = UTree::<Sands, UnbiasedStore>::from_json(&v.to_string()).unwrap_err();
    assert!(e.to_string().contains("not adjacent"), "{e}");
}

/// An environment that misbehaves in a chosen way.
struct Faulty {
    spec: EnvSpec,
    fault: u8,
    t: usize,
}

impl Env for Faulty {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }
    fn reset(&mut self, _rng: &mut Rng, obs: &mut Vec<f64>) {
        self.t = 0;
        obs.extend_from_slice(&[0.0, 0.5]);
    }
    fn step(&mut self, _a: usize, _rng: &mut Rng, obs: &mut Vec<f64>) -> Step {
        self.t += 1;
        let mut reward = -0.01;
        match (self.fault, self.t) {
            (1, 3) => obs.push(1.0),
            (2, 3) => obs.extend_from_slice(&[1.0, f64::NAN]),
            (3, 3) => obs.extend_from_slice(&[7.0, 0.0]),
            (4, 3) => obs.extend_from_slice(&[0.5, 0.0]),
            (5, 3) => {
                obs.extend_from_slice(&[1.0, 0.0]);
                reward = f64::INFINITY;
            }
            _ => obs.extend_from_slice(&[1.0, 0.25]),
        }
        Step {
            reward,
            status: if self.t >= 5 {
                Status::Terminated
            } else {
                Status::Running
            },
            success: false,
        }
    }
}

#[test]
fn bad_environment_output_is_a_clear_error() {
    let spec = EnvSpec {
        name: "faulty".into(),
        features: vec![Feature::discrete("k", 0, 3), Feature::continuous("x", 0.0, 1.0)],
        actions: vec!["a".into(), "b".into()],
    };
    let expect = [
        (1, "wrote 1 values but its spec declares 2"),
        (2, "`x` is NaN"),
        (3, "integer in 0..=3"),
        (4, "integer in 0..=3"),
        (5, "non-finite reward"),
    ];
    for (fault, msg) in expect {
        let mut env = Faulty {
            spec: spec.clone(),
            fault,
            t: 0,
        };
        let p = UTreeParams::new().capacity(20).min_leaf_samples(10).check().unwrap();
        let mut a: UTree<Sands, UnbiasedStore> = UTree::new(&spec, p, Sands::new(0.1).unwrap()).unwrap();
        let e = train(&mut env, &mut a, 3, 1, 1, |_, _, _| {}).unwrap_err();
        assert!(e.to_string().contains(msg), "fault {fault}: {e}");
    }
    // A good run of the same env works.
    let mut env = Faulty {
        spec: spec.clone(),
        fault: 0,
        t: 0,
    };
    let mut a = Sarsa::new(&spec, SarsaParams::new().check().unwrap()).unwrap();
    train(&mut env, &mut a, 3, 1, 1, |_, _, _| {}).unwrap();
}

#[test]
fn bad_specs_and_params_are_clear_errors() {
    let mut spec = EnvSpec {
        name: "s".into(),
        features: vec![],
        actions: vec!["a".into()],
    };
    assert!(spec
        .validate()
        .unwrap_err()
        .to_string()
        .contains("no observation features"));
    spec.features = vec![Feature::discrete("k", 3, 1)];
    assert!(spec.validate().unwrap_err().to_string().contains("empty range"));
    spec.features = vec![Feature::continuous("x", 0.0, f64::INFINITY)];
    assert!(spec.validate().unwrap_err().to_string().contains("finite bounds"));
    spec.features = vec![Feature::discrete("k", 0, 1), Feature::discrete("k", 0, 1)];
    assert!(spec.validate().unwrap_err().to_string().contains("used twice"));

    let e = UTreeParams::new().min_leaf_samples(400).check().unwrap_err();
    assert!(e.to_string().contains("min_leaf_samples"), "{e}");
    assert!(UTreeParams::new().alpha(0.0).check().is_err());
    assert!(UTreeParams::new().gamma(1.0).check().is_err());
    assert!(UTreeParams::new().threshold(f64::NAN).check().is_err());
    assert!(UTreeParams::new().min_side(0).check().is_err());
    let e = UTreeParams::new().reevaluate_after(0).check().unwrap_err();
    assert!(e.to_string().contains("reevaluate_after"), "{e}");
    let e = UTreeParams::new().max_leaves(Some(0)).check().unwrap_err();
    assert!(e.to_string().contains("max_leaves"), "{e}");
    let eps = EpsilonSchedule {
        decay: 1.5,
        ..Default::default()
    };
    assert!(UTreeParams::new()
        .epsilon(eps)
        .check()
        .unwrap_err()
        .to_string()
        .contains("epsilon.decay"));
    assert!(SarsaParams::new().bins(0).check().is_err());
    assert!(Method::parse("ksx").unwrap_err().to_string().contains("sands"));
}

#[test]
fn epsilon_schedule_follows_the_paper() {
    let e = EpsilonSchedule::default();
    assert_eq!(e.after(0), 0.2);
    assert!((e.after(100_000) - 0.2 * 0.99999f64.powi(100_000)).abs() < 1e-12);
    assert!((e.after(95_000) - 0.0774).abs() < 1e-3);
}

#[test]
fn kss_start_up_barrier_is_visible() {
    // At a confidence above the barrier the root never splits.
    let mut env = GridFootball::with_opponents(Opponents::Static);
    let p = UTreeParams::new().threshold(0.999).check().unwrap();
    let mut a: UTree<Ks, UnbiasedStore> = UTree::new(env.spec(), p, Ks::new()).unwrap();
    train(&mut env, &mut a, 300, 1, 100, |_, _, _| {}).unwrap();
    assert_eq!(a.tree().n_leaves(), 1);
    assert!(a.process_stats().evaluations > 0);
}

fn example(name: &str) -> std::path::PathBuf {
    // target/<profile>/deps/<test> -> target/<profile>/examples/<name>
    let exe = std::env::current_exe().unwrap();
    exe.parent().unwrap().parent().unwrap().join("examples").join(name)
}

/// Run an example; it must succeed. Returns its standard output.
fn run_example<S: AsRef<std::ffi::OsStr>>(name: &str, args: &[S]) -> String {
    let o = std::process::Command::new(example(name))
        .args(args)
        .output()
        .expect("the example is built by cargo test");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8(o.stdout).unwrap()
}

/// Run an example with `--json`-style output: the last line, parsed.
fn example_json<S: AsRef<std::ffi::OsStr>>(name: &str, args: &[S]) -> serde_json::Value {
    let stdout = run_example(name, args);
    let last = stdout.lines().last().unwrap_or_default();
    serde_json::from_str(last).unwrap_or_else(|e| panic!("{name}: last line is not JSON ({e}): {last}"))
}

/// `args`, then `--json --quiet --out <out>`.
fn json_args(args: &[&str], out: &std::path::Path) -> Vec<std::ffi::OsString> {
    let mut v: Vec<std::ffi::OsString> = args.iter().map(Into::into).collect();
    v.extend(["--json", "--quiet", "--out"].map(Into::into));
    v.push(out.into());
    v
}

/// Run an example with bad arguments; it must fail. Returns its standard error.
fn example_error(name: &str, args: &[&str]) -> String {
    let o = std::process::Command::new(example(name)).args(args).output().unwrap();
    assert!(!o.status.success(), "{name} {args:?} succeeded");
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn grid_football_example_quick_mode() {
    let run = || {
        let mut v = example_json(
            "grid_football",
            &[
                "--opponents",
                "offender",
                "--method",
                "sands",
                "--episodes",
                "300",
                "--seed",
                "4",
                "--json",
                "--quiet",
            ],
        );
        for k in [
            "moves_last",
            "leaves",
            "episodes",
            "seed",
            "method",
            "opponents",
            "wall_s",
        ] {
            assert!(v.get(k).is_some(), "missing {k} in {v}");
        }
        v.as_object_mut().unwrap().remove("wall_s");
        v
    };
    assert_eq!(run(), run());
    assert!(example_error("grid_football", &["--method", "nope"]).contains("use one of"));
}

/// The physics job's smoke test: a short run writes its files and JSON,
/// and `--config <out>/config.toml` replays it with the same numbers.
#[test]
fn rapier_football_example_quick_mode() {
    let base = std::env::temp_dir().join(format!("utree-rf-{}", std::process::id()));
    let (out, again) = (base.join("first"), base.join("again"));
    std::fs::create_dir_all(&base).unwrap();
    let cfg = base.join("quick.toml");
    std::fs::write(&cfg, "episodes = 12\nseed = 2\n[eval]\nepisodes = 3\n").unwrap();
    let numbers = |mut v: serde_json::Value| {
        fn strip(v: &mut serde_json::Value) {
            if let Some(o) = v.as_object_mut() {
                o.remove("wall_s");
                o.remove("argv");
                o.values_mut().for_each(strip);
            }
        }
        strip(&mut v);
        v
    };
    let v = example_json(
        "rapier_football",
        &json_args(&["--config", cfg.to_str().unwrap()], &out),
    );
    for m in ["sarsa", "sands", "smgr"] {
        for k in ["goal_rate", "mean_steps", "leaves", "wall_s"] {
            assert!(v["methods"][m].get(k).is_some(), "missing {m}.{k}");
        }
        for k in ["greedy", "explore"] {
            assert!(v["methods"][m][k]["goal_rate"].is_number(), "missing {m}.{k}");
        }
    }
    assert!(v["reflex"]["explore"]["mean_steps"].is_number());
    for f in [
        "table.md",
        "curves.svg",
        "config.toml",
        "sands_tree.dot",
        "sands_rules.txt",
        "episode.svg",
    ] {
        assert!(out.join(f).exists(), "missing {f}");
    }
    let svg = std::fs::read_to_string(out.join("episode.svg")).unwrap();
    assert!(svg.contains("animateTransform"));
    let written = out.join("config.toml");
    let replay = example_json(
        "rapier_football",
        &json_args(&["--config", written.to_str().unwrap()], &again),
    );
    assert_eq!(numbers(replay), numbers(v));
    assert!(example_error("rapier_football", &["--methods", "sands,sands"]).contains("listed twice"));
    let _ = std::fs::remove_dir_all(&base);
}

#[test]
fn custom_robot_example_quick_mode() {
    let s = run_example("custom_robot", &["--episodes", "60", "--seed", "3"]);
    assert!(
        s.contains("| SANDS |") && s.contains("flat SARSA") && s.contains("splits per feature"),
        "{s}"
    );
}

/// A corridor `x = 0..=5` from 0 to a +1 goal at 5 (no step cost).
struct Chain {
    spec: EnvSpec,
    x: i64,
}

impl Chain {
    fn new() -> Self {
        Chain {
            spec: EnvSpec {
                name: "chain".into(),
                features: vec![Feature::discrete("x", 0, 5)],
                actions: vec!["left".into(), "right".into()],
            },
            x: 0,
        }
    }
}

impl Env for Chain {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }
    fn reset(&mut self, _rng: &mut Rng, obs: &mut Vec<f64>) {
        self.x = 0;
        obs.push(0.0);
    }
    fn step(&mut self, action: usize, _rng: &mut Rng, obs: &mut Vec<f64>) -> Step {
        self.x = (self.x + if action == 1 { 1 } else { -1 }).clamp(0, 5);
        obs.push(self.x as f64);
        if self.x == 5 {
            Step::terminated(1.0)
        } else {
            Step::running(0.0)
        }
    }
}

#[test]
fn sarsa_lambda_carries_a_goal_back_to_the_start_in_one_episode() {
    let q_start = |lambda: f64| {
        let mut env = Chain::new();
        let eps = EpsilonSchedule {
            start: 0.0,
            decay: 1.0,
            min: 0.0,
        };
        let p = SarsaParams::new()
            .gamma(0.99)
            .epsilon(eps)
            .lambda(lambda)
            .check()
            .unwrap();
        let mut a = Sarsa::new(env.spec(), p).unwrap();
        train(&mut env, &mut a, 1, 3, 1, |_, _, _| {}).unwrap();
        (a.q_values(&[0.0]), a.q_values(&[4.0]))
    };
    // One-step SARSA: only the last pair before the goal learns.
    let (start, last) = q_start(0.0);
    assert_eq!(start, vec![0.0, 0.0]);
    assert!(last[1] > 0.0);
    // SARSA(1): the goal reaches the start state at once, discounted.
    let (start, last) = q_start(1.0);
    assert!(start.iter().any(|&q| q > 0.0), "{start:?}");
    assert!(last[1] > start.iter().cloned().fold(0.0, f64::max));
    assert!(SarsaParams::new().lambda(1.5).check().is_err());
    assert!(UTreeParams::new().lambda(-0.5).check().is_err());
}

#[test]
fn utree_lambda_is_deterministic_and_learns() {
    let run = || {
        let mut env = GridFootball::with_opponents(Opponents::Static);
        let p = UTreeParams::new().threshold(0.01).lambda(0.8).check().unwrap();
        let mut a: UTree<Sands, UnbiasedStore> = UTree::new(env.spec(), p, Sands::new(0.1).unwrap()).unwrap();
        let log = train(&mut env, &mut a, 8000, 5, 1000, |_, _, _| {}).unwrap();
        a.tree().check_invariants().unwrap();
        (log.mean_length_last(0.1), a.to_json().unwrap())
    };
    let (m1, t1) = run();
    let (m2, t2) = run();
    assert_eq!(m1.to_bits(), m2.to_bits());
    assert_eq!(t1, t2);
    assert!(m1 < 40.0, "{m1}");
}

/// Multi-step samples (`sample_steps`, not in the paper): each stored
/// sample holds the discounted return of the next k steps and bootstraps
/// with gamma^k; at the end of an episode the last samples are shorter,
/// terminal (0) or bootstrapping from the final observation (truncation).
#[test]
fn multi_step_samples_hold_k_step_returns() {
    for truncated in [false, true] {
        let spec = EnvSpec {
            name: "line".into(),
            features: vec![Feature::discrete("t", 0, 10)],
            actions: vec!["a".into(), "b".into()],
        };
        let p = UTreeParams::new()
            .gamma(0.5)
            .sample_steps(3)
            .epsilon(EpsilonSchedule {
                start: 0.0,
                decay: 1.0,
                min: 0.0,
            })
            .check()
            .unwrap();
        let mut agent = UTree::<_, UnbiasedStore>::new(&spec, p, Sands::new(0.1).unwrap()).unwrap();
        let mut rng = utree::rng::rng_from_seed(1);
        agent.begin_episode(&[0.0], &mut rng);
        for t in 0..5 {
            let r = (t + 1) as f64;
            let step = match (t, truncated) {
                (4, false) => Step::terminated(r),
                (4, true) => Step::truncated(r),
                _ => Step::running(r),
            };
            agent.observe(&[t as f64], 1, step, &[(t + 1) as f64], &mut rng);
        }
        let tree = agent.tree();
        let b = &tree.leaf(0).samples;
        let got: Vec<(f64, f64, u8, f64)> = (0..b.len())
            .map(|i| {
                (
                    b.obs(tree.coder(), i)[0],
                    b.reward(i),
                    b.steps(i),
                    b.next_obs(tree.coder(), i)[0],
                )
            })
            .collect();
        let want = if truncated {
            vec![
                (0.0, 2.75, 3, 3.0),
                (1.0, 4.5, 3, 4.0),
                (2.0, 6.25, 3, 5.0),
                (3.0, 6.5, 2, 5.0),
                (4.0, 5.0, 1, 5.0),
            ]
        } else {
            vec![
                (0.0, 2.75, 3, 3.0),
                (1.0, 4.5, 3, 4.0),
                (2.0, 6.25, 0, 5.0),
                (3.0, 6.5, 0, 5.0),
                (4.0, 5.0, 0, 5.0),
            ]
        };
        assert_eq!(got, want, "truncated: {truncated}");
    }
    assert!(UTreeParams::new().sample_steps(0).check().is_err());
}

/// One continuous feature `x` in `[0, 1]` and two actions.
fn line_spec() -> EnvSpec {
    EnvSpec {
        name: "line".into(),
        features: vec![Feature::continuous("x", 0.0, 1.0)],
        actions: vec!["a".into(), "b".into()],
    }
}

/// With `ChildQ::SampleMean`, each child of a split starts with the mean
/// `V(T)` of its side's samples per action (terminal samples: `V(T) = r`),
/// and keeps the parent's `Q(a)` for an action with fewer than `min_side`
/// samples on its side.
#[test]
fn sample_mean_children_start_at_their_sides_sample_means() {
    let spec = line_spec();
    let p = UTreeParams::new()
        .threshold(-1.0)
        .capacity(60)
        .min_leaf_samples(40)
        .child_q(ChildQ::SampleMean)
        .check()
        .unwrap();
    let mut agent: UTree<Sands, BiasedStore> = UTree::new(&spec, p, Sands::new(0.1).unwrap()).unwrap();
    let mut rng = rng_from_seed(3);
    // Action 0 pays x below 0.5 and 2x above; action 1 is taken twice only
    // (fewer than `min_side` on any side), so both children keep Q(1).
    let sample = |i: usize| {
        let x = (i as f64 + 0.5) / 50.0;
        let a = usize::from(i >= 48);
        (x, a, if x < 0.5 { x } else { 2.0 * x } + a as f64)
    };
    for i in 0..50 {
        let (x, a, r) = sample(i);
        agent.begin_episode(&[x], &mut rng);
        agent.observe(&[x], a, Step::terminated(r), &[x], &mut rng);
    }
    let parent_q1 = agent.tree().q(0)[1];
    let best = agent.evaluate_leaf(0).expect("a candidate");
    let mut expect = [[(0.0, 0usize); 2]; 2];
    for i in 0..50 {
        let (x, a, r) = sample(i);
        let side = usize::from(x > best.threshold);
        expect[side][a].0 += r;
        expect[side][a].1 += 1;
    }
    assert_eq!(agent.process().unwrap(), 1);
    let (l, r) = (agent.tree().lookup(&[0.0]), agent.tree().lookup(&[1.0]));
    assert_ne!(l, r);
    for (side, leaf) in [(0, l), (1, r)] {
        for (a, &(sum, n)) in expect[side].iter().enumerate() {
            let q = agent.tree().q(leaf)[a];
            if n >= 3 {
                assert!(
                    (q - sum / n as f64).abs() < 1e-12,
                    "side {side} action {a}: {q} vs {}",
                    sum / n as f64
                );
            } else {
                assert_eq!(q, parent_q1, "side {side} action {a} keeps the parent's Q");
            }
        }
    }
    assert!("mean".parse::<ChildQ>().unwrap() == ChildQ::SampleMean);
    let e = "average".parse::<ChildQ>().unwrap_err().to_string();
    assert!(e.contains("`copy`"), "{e}");
}

#[test]
fn screening_stops_a_run_stuck_at_the_episode_cap() {
    // Above KS's start-up barrier the tree stays one leaf and nearly every
    // static-task episode runs to the cap: a screening run stops at the
    // first block of `curve_every` episodes after the first 10%.
    let mut env = GridFootball::with_opponents(Opponents::Static);
    let mut cfg = RunConfig::new(Method::Uks, 400, 3);
    cfg.threshold = Some(0.999);
    cfg.curve_every = 20;
    cfg.stop_above_moves = Some(500.0);
    let (res, _) = run(&mut env, &cfg, |_, _| {}).unwrap();
    assert!(res.stopped);
    assert_eq!(res.episodes, 40, "stopped at the first block past 10% of 400 episodes");
    // The same run without the rule goes to the end.
    cfg.stop_above_moves = None;
    let (full, _) = run(&mut env, &cfg, |_, _| {}).unwrap();
    assert!(!full.stopped && full.episodes == 400 && full.mean_length_last > 500.0);
}

/// The goal-rate curve counts, per block of `curve_every` episodes (the
/// last one shorter), the episodes that end with a goal, as the progress
/// callback sees them; its last full block is `goal_rate_last` when that
/// block is the last 10%.
#[test]
fn goal_curve_counts_the_goals_of_every_block() {
    for episodes in [400, 410] {
        let mut env = GridFootball::with_opponents(Opponents::Static);
        let mut cfg = RunConfig::new(Method::Sarsa, episodes, 4);
        cfg.curve_every = 40;
        let mut goals = Vec::new();
        let (res, _) = run(&mut env, &cfg, |_, st| {
            goals.push(st.status == Status::Terminated && st.last_reward > 0.0)
        })
        .unwrap();
        assert_eq!(res.success_curve.len(), episodes.div_ceil(40));
        for (i, (rate, block)) in res.success_curve.iter().zip(goals.chunks(40)).enumerate() {
            let expect = block.iter().filter(|&&g| g).count() as f64 / block.len() as f64;
            assert_eq!(*rate, expect, "{episodes} episodes, block {i}");
        }
        assert!(goals.iter().any(|&g| g), "no goal in {episodes} episodes");
        if episodes == 400 {
            assert_eq!(res.success_curve[9], res.success_rate_last);
        }
    }
}

#[test]
fn lockstep_runs_are_bit_identical_to_runs_one_at_a_time() {
    // Flat SARSA (the case lockstep is for), a tree on each store, and a
    // run that stops early (stuck at the episode cap) beside runs that go
    // on: every run's result and agent match a run of its own.
    let kinds = [Opponents::Midfielder, Opponents::Offender, Opponents::Static];
    let cases: Vec<(Method, Vec<RunConfig>)> = vec![
        (
            Method::Sarsa,
            (0..3).map(|i| RunConfig::new(Method::Sarsa, 300, 10 + i)).collect(),
        ),
        (
            Method::Sands,
            (0..2).map(|i| RunConfig::new(Method::Sands, 200, 20 + i)).collect(),
        ),
        (Method::Ks, {
            let mut v: Vec<RunConfig> = (0..3).map(|i| RunConfig::new(Method::Ks, 200, 30 + i)).collect();
            v[1].threshold = Some(0.999);
            v[1].curve_every = 20;
            v[1].stop_above_moves = Some(500.0);
            for c in &mut v {
                c.curve_every = 20;
            }
            v
        }),
    ];
    for (m, cfgs) in cases {
        for kind in kinds {
            let mut envs: Vec<GridFootball> = cfgs.iter().map(|_| GridFootball::with_opponents(kind)).collect();
            let together = utree::train::experiment::run_lockstep(&mut envs, &cfgs).unwrap();
            assert_eq!(together.len(), cfgs.len());
            if m == Method::Ks {
                assert!(
                    together[1].0.stopped && !together[0].0.stopped,
                    "{kind}: the stuck run stops alone"
                );
            }
            for (cfg, (res, trained)) in cfgs.iter().zip(&together) {
                let mut env = GridFootball::with_opponents(kind);
                let (alone, alone_trained) = run(&mut env, cfg, |_, _| {}).unwrap();
                let strip = |r: &utree::train::experiment::RunResult| {
                    let mut r = r.clone();
                    r.wall_s = 0.0;
                    r
                };
                assert_eq!(strip(res), strip(&alone), "{m} vs {kind}, seed {}", cfg.seed);
                let probe = [
                    [1.0, 1.0, 5.0, 5.0, 0.0, 3.0, 2.0, 3.0, 4.0],
                    [4.0, 3.0, 4.0, 3.0, 1.0, 3.0, 2.0, 3.0, 4.0],
                ];
                for obs in probe {
                    assert_eq!(
                        trained.agent().greedy_action(&obs),
                        alone_trained.agent().greedy_action(&obs)
                    );
                }
            }
        }
    }
    // Mixed batches are refused with a message.
    let mut envs = vec![
        GridFootball::with_opponents(Opponents::Static),
        GridFootball::with_opponents(Opponents::Static),
    ];
    let mixed = [
        RunConfig::new(Method::Sarsa, 10, 1),
        RunConfig::new(Method::Sands, 10, 2),
    ];
    let e = utree::train::experiment::run_lockstep(&mut envs, &mixed)
        .unwrap_err()
        .to_string();
    assert!(e.contains("share the method"), "{e}");
}

#[test]
fn lockstep_example_quick_mode() {
    let v = example_json(
        "lockstep",
        &[
            "--opponents",
            "static",
            "--episodes",
            "200",
            "--batches",
            "1,3",
            "--json",
        ],
    );
    let b = v["batches"].as_array().unwrap();
    assert_eq!(b.len(), 2);
    assert_eq!(b[1]["runs"], 3);
    assert!(b.iter().all(|r| r["ns_per_step"].as_f64().unwrap() > 0.0));
    assert!(example_error("lockstep", &["--batches", "0"]).contains("positive integers"));
}

/// Run records written before the renames (`moves_last`, `goal_rate_last`,
/// `moves_curve`, `goal_curve`) still parse as a `RunResult`, and a result
/// keeps its figures through JSON.
#[test]
fn old_run_records_parse_under_the_new_names() {
    let old = r#"{"method": "sands", "opponents": "static", "run": 0, "seed": 5, "episodes": 100000, "threshold": 0.01, "tau": 0.1, "moves_last": 11.5653, "leaves": 2452, "depth": 7, "goal_rate_last": 0.999, "evaluations": 3, "steps": 1394610, "wall_s": 0.1, "moves_curve": [133.912, 26.141], "goal_curve": [0.5, 1.0], "leaves_curve": [1122, 1122], "greedy_moves": 10.4, "stopped": false}"#;
    let r: utree::train::RunResult = serde_json::from_str(old).unwrap();
    assert_eq!(r.mean_length_last, 11.5653);
    assert_eq!(r.success_rate_last, 0.999);
    assert_eq!(r.length_curve, vec![133.912, 26.141]);
    assert_eq!(r.success_curve, vec![0.5, 1.0]);
    let back: utree::train::RunResult = serde_json::from_str(&serde_json::to_string(&r).unwrap()).unwrap();
    assert_eq!(back, r);
}
