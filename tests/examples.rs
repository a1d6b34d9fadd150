//! One quick smoke test per example, each run as a subprocess from the
//! binaries `cargo test` builds.

mod common;

use common::json::numbers;

fn example(name: &str) -> std::path::PathBuf {
    // target/<profile>/deps/<test> -> target/<profile>/examples/<name>
    let exe = std::env::current_exe().unwrap();
    exe.parent().unwrap().parent().unwrap().join("examples").join(name)
}

/// Run an example; it must succeed. Returns its standard output.
fn run_example<S: AsRef<std::ffi::OsStr>>(name: &str, args: &[S]) -> String {
    run_example_in(name, args, std::path::Path::new("."))
}

/// [`run_example`] from the working directory `dir`.
fn run_example_in<S: AsRef<std::ffi::OsStr>>(name: &str, args: &[S], dir: &std::path::Path) -> String {
    let o = std::process::Command::new(example(name))
        .args(args)
        .current_dir(dir)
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
        // Timing and memory vary between runs; the rest must not.
        v.as_object_mut().unwrap().remove("wall_s");
        v.as_object_mut().unwrap().remove("peak_rss_mb");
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
        "sarsa_episodes.svg",
        "sands_episodes.svg",
        "smgr_episodes.svg",
    ] {
        assert!(out.join(f).exists(), "missing {f}");
    }
    let svg = std::fs::read_to_string(out.join("sands_episodes.svg")).unwrap();
    assert!(svg.contains("animateTransform") && svg.contains("in 4 starts"));
    for m in ["sarsa", "sands", "smgr"] {
        let pictured = v["methods"][m]["pictured"].as_array().unwrap();
        assert_eq!(pictured.len(), 4, "{m}");
        assert!(pictured
            .iter()
            .all(|e| e["outcome"].is_string() && e["steps"].is_number()));
    }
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

#[test]
fn compare_example_quick_mode() {
    let out = std::env::temp_dir().join(format!("utree-compare-example-{}", std::process::id()));
    let args = json_args(
        &[
            "--env",
            "grid",
            "--opponents",
            "static",
            "--seeds",
            "1-2",
            "--episodes",
            "200",
            "--eval-episodes",
            "3",
        ],
        &out,
    );
    let j = example_json("compare", &args);
    for m in ["sarsa", "sands", "smgr"] {
        assert!(j["methods"][m]["goal_rate"]["mean"].is_number(), "{j}");
        assert_eq!(j["methods"][m]["seeds"], 2);
    }
    assert_eq!(j["paired"]["sands-sarsa"]["n"], 2);
    let runs = std::fs::read_to_string(out.join("runs.jsonl")).unwrap();
    assert_eq!(runs.lines().count(), 6);
    assert!(out.join("curves.svg").exists() && out.join("table.md").exists());
    let err = example_error(
        "compare",
        &[
            "--env",
            "grid",
            "--methods",
            "sands,sands",
            "--quiet",
            "--out",
            out.to_str().unwrap(),
        ],
    );
    assert!(err.contains("listed twice"), "{err}");
    let err = example_error("compare", &["--env", "maze"]);
    assert!(err.contains("grid"), "{err}");
    let _ = std::fs::remove_dir_all(&out);
}

/// A long grid run keeps its memory bounded: the tree's leaves hold at most
/// `capacity` samples each, and the training log 14 bytes per episode. The
/// short version of the 10-million-step run in docs/reliability.md.
#[test]
fn a_long_grid_run_stays_within_its_memory_bound() {
    let v = example_json("grid_football", &["--episodes", "30000", "--json", "--quiet"]);
    let steps = v["steps"].as_u64().unwrap();
    assert!(steps > 1_000_000, "{steps} steps");
    let Some(mb) = v["peak_rss_mb"].as_f64() else {
        eprintln!("peak memory not reported on this system: check skipped");
        return;
    };
    assert!(mb < 64.0, "peak memory {mb} MB after {steps} steps");
}

/// The classic suite's example runs every task and writes its summary, and
/// draws the task's reference policies in its size picture.
#[test]
fn classic_example_quick_mode() {
    let dir = std::env::temp_dir().join(format!("utree-classic-{}", std::process::id()));
    let references = [
        ("cartpole", Some("hand-written tree, 4 leaves")),
        ("mountaincar", Some("hand-written tree, 2 leaves")),
        ("acrobot", None),
        ("cliffwalking", None),
        ("frozenlake", None),
        ("navigation", Some("hand-written controller (not a tree, no size)")),
    ];
    for (env, reference) in references {
        let out = dir.join(env);
        let v = example_json(
            "classic",
            &[
                "--env",
                env,
                "--seeds",
                "1-2",
                "--episodes",
                "20",
                "--eval-episodes",
                "2",
                "--json",
                "--quiet",
                "--out",
                out.to_str().unwrap(),
            ],
        );
        for m in ["sarsa", "sands", "smgr"] {
            assert!(v["methods"][m]["mean_return"]["mean"].is_number(), "{env} {m}: {v}");
        }
        assert!(out.join("summary.json").exists() && out.join("runs.jsonl").exists());
        let svg = std::fs::read_to_string(out.join("size.svg")).unwrap();
        match reference {
            Some(label) => assert!(svg.contains(label), "{env}: {label} is drawn"),
            None => assert!(!svg.contains("hand-written"), "{env} has no reference"),
        }
    }
    assert!(example_error("classic", &["--env", "pong"]).contains("use cartpole"));
    let _ = std::fs::remove_dir_all(&dir);
}

/// The distractor example runs, writes its table and picture.
#[test]
fn distractors_example_quick_mode() {
    let out = std::env::temp_dir().join(format!("utree-distractors-{}", std::process::id()));
    let stdout = run_example(
        "distractors",
        &[
            "--k",
            "0,2",
            "--seeds",
            "1",
            "--episodes",
            "20",
            "--quiet",
            "--out",
            out.to_str().unwrap(),
        ],
    );
    assert!(stdout.contains("| 2 |"), "{stdout}");
    assert!(out.join("distractors.svg").exists() && out.join("k2").join("summary.json").exists());
    let _ = std::fs::remove_dir_all(&out);
}

/// The anytime example evaluates each checkpoint exactly and writes its
/// records, table and picture; bad arguments are one-line errors.
#[test]
fn anytime_example_quick_mode() {
    let out = std::env::temp_dir().join(format!("utree-anytime-{}", std::process::id()));
    let stdout = run_example(
        "anytime",
        &[
            "--opponents",
            "static",
            "--methods",
            "sands",
            "--seeds",
            "1",
            "--episodes",
            "400",
            "--every",
            "200",
            "--quiet",
            "--out",
            out.to_str().unwrap(),
        ],
    );
    assert!(stdout.contains("| sands | 400 |"), "{stdout}");
    let lines = std::fs::read_to_string(out.join("anytime.jsonl")).unwrap();
    assert_eq!(lines.lines().count(), 2);
    for l in lines.lines() {
        let v: serde_json::Value = serde_json::from_str(l).unwrap();
        // Static opponents: the greedy policy's exact moves are at least the optimum.
        assert!(v["greedy_moves"].as_f64().unwrap() >= 10.42, "{l}");
    }
    assert!(out.join("anytime.svg").exists());
    // Redrawn from its record: the same table.
    let again = out.join("again");
    let redrawn = run_example(
        "anytime",
        &[
            "--opponents",
            "static",
            "--methods",
            "sands",
            "--from",
            out.join("anytime.jsonl").to_str().unwrap(),
            "--out",
            again.to_str().unwrap(),
        ],
    );
    let table = |s: &str| s.lines().filter(|l| l.starts_with('|')).collect::<Vec<_>>().join("\n");
    assert_eq!(table(&redrawn), table(&stdout));
    std::fs::write(out.join("bad.jsonl"), "{not json\n").unwrap();
    let bad = out.join("bad.jsonl");
    assert!(example_error(
        "anytime",
        &["--from", bad.to_str().unwrap(), "--out", again.to_str().unwrap()]
    )
    .contains("line 1"));
    assert!(example_error("anytime", &["--methods", "sarsa"]).contains("tree methods"));
    assert!(example_error("anytime", &["--every", "0"]).contains("at least 1"));
    let _ = std::fs::remove_dir_all(&out);
}

/// `grid_football --greedy-exact` adds the exact moves of the greedy policy.
#[test]
fn grid_football_greedy_exact() {
    let v = example_json(
        "grid_football",
        &[
            "--opponents",
            "static",
            "--episodes",
            "300",
            "--greedy-exact",
            "--quiet",
            "--json",
        ],
    );
    let g = v["greedy_moves"].as_f64().unwrap();
    assert!(g >= 10.42 && g.is_finite(), "{v}");
}

#[test]
fn fixed_partition_example_learns_on_the_reference_leaves() {
    let out = run_example("fixed_partition", &["--seeds", "1"]);
    let rows: Vec<Vec<&str>> = out
        .lines()
        .filter(|l| l.starts_with("| CartPole") || l.starts_with("| MountainCar"))
        .map(|l| l.trim_matches('|').split('|').map(str::trim).collect())
        .collect();
    assert_eq!(rows.len(), 4, "{out}");
    // CartPole: the table has one row per reference leaf, and on those
    // 4 leaves the library's SARSA holds the pole to the time limit.
    assert_eq!(rows[0][4], "4", "{out}");
    assert_eq!(rows[0][3], "500.0", "{out}");
    assert_eq!(rows[2][4], "2", "{out}");
    let e = example_error("fixed_partition", &["--seeds", "5-1"]);
    assert!(e.contains("--seeds") && e.contains("must go up"), "{e}");
    let e = example_error("fixed_partition", &["--seeds", ""]);
    assert!(e.contains("at least one seed"), "{e}");
}

/// The suite runs its tasks on one setting, writes each task's folder and
/// a summary that names every option the setting was given, and refuses a
/// bad exploration range by saying what it takes.
#[test]
fn suite_example_quick_mode() {
    let dir = std::env::temp_dir().join(format!("utree-suite-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let args = [
        "--tasks",
        "cartpole,cliffwalking",
        "--methods",
        "sarsa,sands",
        "--seeds",
        "1",
        "--budget",
        "0.005",
        "--hold",
        "2",
        "--set",
        "utree.lambda=0.5",
        "--label",
        "smoke",
        "--quiet",
        "--loops",
    ];
    run_example_in("suite", &args, &dir);
    let out = dir.join("out/suite/smoke");
    let summary = std::fs::read_to_string(out.join("summary.md")).unwrap();
    assert!(
        summary.starts_with("settings: --set utree.lambda=0.5 --hold 2 --budget 0.005\n"),
        "{summary}"
    );
    assert!(!summary.contains("NaN"), "one seed has no interval: {summary}");
    // Each task's frozen greedy endings: one row per run, the episodes
    // sorted into successes, failures and time-outs.
    assert_eq!(
        summary.matches("frozen greedy endings, 100 episodes per run").count(),
        2,
        "{summary}"
    );
    let rows: Vec<&str> = summary
        .lines()
        .filter(|l| l.starts_with("| sarsa | 1 |") || l.starts_with("| sands | 1 |"))
        .collect();
    assert_eq!(rows.len(), 4, "{summary}");
    for row in rows {
        let cells: Vec<usize> = row
            .split('|')
            .skip(3)
            .take(4)
            .map(|c| c.trim().parse().unwrap())
            .collect();
        assert_eq!(cells[0] + cells[1] + cells[2], 100, "{row}");
        assert!(cells[3] <= cells[2], "loops are time-outs: {row}");
    }
    for task in ["cartpole", "cliffwalking"] {
        assert!(summary.contains(&format!("## {task}\n")), "{summary}");
        assert!(out.join(format!("{task}.jsonl")).exists(), "{task}: runs recorded");
        assert!(out.join(task).join("size.svg").exists(), "{task}: picture drawn");
    }
    let err = example_error("suite", &["--tasks", "cartpole", "--explore", "0.1,0.5"]);
    assert!(err.contains("0 < END <= START <= 1"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The runs behind README's classic and physics tables were recorded with
/// today's settings: the command that made each table, pointed at a copy of
/// its recorded runs, has nothing left to run. A change of the defaults or
/// of a task fails here until the tables are rerun.
#[test]
fn the_readme_tables_are_recorded_with_todays_settings() {
    let base = std::env::temp_dir().join(format!("utree-recorded-{}", std::process::id()));
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("docs");
    let classic = [
        "cartpole",
        "mountaincar",
        "acrobot",
        "cliffwalking",
        "frozenlake",
        "navigation",
    ];
    let mut cases: Vec<(String, &str, Vec<String>, usize)> = classic
        .iter()
        .map(|t| {
            let args = format!("--env {t} --seeds 1-5 --methods sarsa,sands,smgr,cqi");
            (
                format!("classic/{t}"),
                "classic",
                args.split(' ').map(String::from).collect(),
                20,
            )
        })
        .collect();
    for kind in ["static", "offender", "midfielder"] {
        let args = format!("--env physics --opponents {kind} --seeds 1-5 --episodes 20000");
        cases.push((
            format!("physics/compare-{kind}"),
            "compare",
            args.split(' ').map(String::from).collect(),
            15,
        ));
    }
    for (folder, name, mut args, runs) in cases {
        let recorded = std::fs::read_to_string(root.join(&folder).join("runs.jsonl")).unwrap();
        // Every run is recorded, so that the command below resumes them all
        // or fails; it never starts a run.
        assert_eq!(recorded.lines().count(), runs, "docs/{folder}/runs.jsonl");
        let out = base.join(&folder);
        std::fs::create_dir_all(&out).unwrap();
        std::fs::write(out.join("runs.jsonl"), &recorded).unwrap();
        args.extend(["--out".into(), out.to_str().unwrap().into()]);
        let o = std::process::Command::new(example(name)).args(&args).output().unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(
            o.status.success(),
            "docs/{folder}: rerun `{name} {}`: {stderr}",
            args.join(" ")
        );
        let all = format!("{runs} of {runs} runs already recorded with these settings; running the other 0");
        assert!(stderr.contains(&all), "docs/{folder}: {stderr}");
    }
    let _ = std::fs::remove_dir_all(&base);
}

/// Deploy trains a little, saves, reloads, drives with the loaded policy
/// (agreeing with the learner on every action) and sorts the driven
/// episodes by how they end, on the same starts.
#[test]
fn deploy_example_quick_mode() {
    let out = std::env::temp_dir().join(format!("utree-deploy-{}", std::process::id()));
    let out_arg = out.to_str().unwrap();
    let v = example_json(
        "deploy",
        &["--train", "--episodes", "5", "--drive", "3", "--json", "--out", out_arg],
    );
    let (goals, time_outs, loops) = (v["goals"].as_u64(), v["time_outs"].as_u64(), v["loops"].as_u64());
    let (goals, time_outs, loops) = (goals.unwrap(), time_outs.unwrap(), loops.unwrap());
    assert!(goals + time_outs <= 3 && loops <= time_outs, "{v}");
    assert_eq!(v["agree"].as_f64(), Some(1.0), "{v}");
    assert!(out.join("policy.json").exists() && out.join("checkpoint.json").exists());
    let _ = std::fs::remove_dir_all(&out);
}
