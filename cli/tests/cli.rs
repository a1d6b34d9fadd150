//! The `utree` command on saved files: what each subcommand prints, and
//! that a bad file or argument ends with a one-line error and exit code 1,
//! never a panic.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use utree::env::{EnvSpec, Feature};
use utree::learn::{Sarsa, SarsaParams};
use utree::policy::{ActMode, FrozenTree, Policy};
use utree::tree::{BiasedStore, ChildQ, Tree};

/// A scratch folder of its own for each test (they run in parallel).
fn dir(test: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("utree-cli-{}-{test}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// [`toy_tree`] saved in `dir`.
fn saved_tree(dir: &Path) -> PathBuf {
    let p = dir.join("toy.json");
    std::fs::write(&p, toy_tree().to_json().unwrap()).unwrap();
    p
}

/// The features `x` (continuous, m) and `cell` (discrete), the actions
/// `left` and `right`.
fn toy_spec() -> EnvSpec {
    EnvSpec {
        name: "toy".into(),
        features: vec![
            Feature::continuous("x", 0.0, 1.0).with_unit("m"),
            Feature::discrete("cell", 0, 4),
        ],
        actions: vec!["left".into(), "right".into()],
    }
}

/// A three-leaf tree over [`toy_spec`], frozen with every leaf: `x <= 0.5`
/// goes right, the rest left (its two leaves there compact into one).
fn toy_tree() -> FrozenTree {
    let mut t: Tree<BiasedStore> = Tree::new(&toy_spec(), 8).unwrap();
    let (l, r) = t.split(0, 0, 0.5, 1.0, ChildQ::CopyParent).unwrap();
    let (_, rr) = t.split(r, 1, 2.5, 1.0, ChildQ::CopyParent).unwrap();
    t.set_q_row(l, &[0.0, 1.0]);
    t.set_q_row(rr, &[2.0, 1.0]);
    for _ in 0..3 {
        t.count_visit(rr);
    }
    FrozenTree::from_tree(&t, "sands", serde_json::Value::Null)
}

fn utree(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_utree")).args(args).output().unwrap()
}

fn ok(args: &[&str]) -> String {
    let o = utree(args);
    assert!(o.status.success(), "{args:?}: {}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8(o.stdout).unwrap()
}

/// The command fails with exit code 1 and one line on stderr that contains `what`.
fn fails(args: &[&str], what: &str) {
    let o = utree(args);
    assert_eq!(o.status.code(), Some(1), "{args:?} should fail");
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: one line, got {err}");
    assert!(err.contains(what), "{args:?}: {err}");
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn every_subcommand_reads_a_saved_tree() {
    let d = dir("subcommands");
    let p = saved_tree(&d);
    let f = p.to_str().unwrap();
    let inspect = ok(&["inspect", f]);
    assert!(inspect.contains("a frozen tree policy"), "{inspect}");
    assert!(inspect.contains("tree: 3 leaves, 5 nodes, depth 2"), "{inspect}");
    assert!(inspect.contains("x [m]  continuous [0, 1], 1 splits"), "{inspect}");
    assert!(inspect.contains("cell  discrete 0..=4, 1 splits"), "{inspect}");
    assert!(
        inspect.contains("learned with 3 leaves (nothing merged at freeze)"),
        "{inspect}"
    );
    assert!(inspect.contains("act mode: greedy (recorded in the file"), "{inspect}");
    let rules = ok(&["rules", f, "--top", "1"]);
    assert!(
        rules.starts_with("L2 (100.0% of visits): x [m] > 0.5 and cell >= 3 -> left (Q=2)"),
        "{rules}"
    );
    assert!(rules.contains("(1 of 3 leaves"), "{rules}");
    assert_eq!(ok(&["rules", f, "--all"]).lines().count(), 3);
    assert!(ok(&["dot", f]).starts_with("digraph utree"));
    assert!(ok(&["dot", f, "--depth", "0"]).contains("subtree: 3 leaves"));
    let rust = ok(&["export", "--lang", "rust", f]);
    assert!(rust.contains("pub fn act(obs: &[f64; N_FEATURES]) -> u8"), "{rust}");
    let c = ok(&["export", "--lang", "c", f, "--name", "toy_act"]);
    assert!(
        c.contains("uint8_t toy_act(const double obs[TOY_ACT_N_FEATURES])"),
        "{c}"
    );
    let svg = d.join("slice.svg");
    ok(&["slice", f, "--x", "x", "--y", "cell", "-o", svg.to_str().unwrap()]);
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.contains("<svg") && text.contains("right") && text.contains("left"));
}

/// A compacted tree recording a mode: `inspect` shows the mode, the kept
/// leaves and the learned ones.
#[test]
fn inspect_shows_the_recorded_mode_and_the_learned_leaves() {
    let d = dir("mode");
    let tree = toy_tree().compacted().with_mode(ActMode::Softmax { tau: 0.5 }).unwrap();
    assert_eq!((tree.n_leaves(), tree.learned_leaves()), (2, 3));
    let p = d.join("softmax.json");
    std::fs::write(&p, tree.to_json().unwrap()).unwrap();
    let inspect = ok(&["inspect", p.to_str().unwrap()]);
    assert!(inspect.contains("tree: 2 leaves, 3 nodes, depth 1"), "{inspect}");
    assert!(
        inspect.contains(
            "learned with 3 leaves, compacted at freeze to these 2 (sibling leaves of one greedy action merged)"
        ),
        "{inspect}"
    );
    assert!(
        inspect.contains("act mode: softmax:0.5 (recorded in the file"),
        "{inspect}"
    );
    let eps = d.join("epsilon.json");
    let tree = toy_tree().with_mode(ActMode::EpsilonSoft { epsilon: 0.1 }).unwrap();
    std::fs::write(&eps, tree.to_json().unwrap()).unwrap();
    assert!(ok(&["inspect", eps.to_str().unwrap()]).contains("act mode: epsilon-soft:0.1 (recorded"));
    // A checkpoint is read as its learner's greedy policy.
    let sarsa = Sarsa::new(&toy_spec(), SarsaParams::default().check().unwrap()).unwrap();
    let ckpt = d.join("checkpoint.json");
    std::fs::write(&ckpt, sarsa.to_json().unwrap()).unwrap();
    let inspect = ok(&["inspect", ckpt.to_str().unwrap()]);
    assert!(
        inspect.contains("act mode: greedy (a checkpoint records none)"),
        "{inspect}"
    );
}

#[test]
fn bad_files_and_arguments_end_in_one_line_errors() {
    let d = dir("errors");
    let p = saved_tree(&d);
    let f = p.to_str().unwrap();
    fails(
        &["inspect", "/nonexistent/utree.json"],
        "cannot read /nonexistent/utree.json",
    );
    let junk = d.join("junk.json");
    std::fs::write(&junk, "not json at all").unwrap();
    fails(&["inspect", junk.to_str().unwrap()], "not a utree file");
    // A truncated file.
    let text = std::fs::read_to_string(&p).unwrap();
    let cut = d.join("cut.json");
    std::fs::write(&cut, &text[..text.len() / 2]).unwrap();
    fails(&["rules", cut.to_str().unwrap()], "cannot load");
    // A file that claims another layout version.
    let old = d.join("old.json");
    std::fs::write(&old, text.replace("\"format\":7", "\"format\":2")).unwrap();
    fails(&["inspect", old.to_str().unwrap()], "layout version 2");
    fails(
        &["slice", f, "--x", "x", "--y", "nope"],
        "no feature `nope`; the features are x, cell",
    );
    fails(&["slice", f, "--x", "x", "--y", "x"], "two different features");
    fails(&["export", "--lang", "rust", f, "--name", "9lives"], "identifier");
    fails(
        &["export", "--lang", "c", f, "-o", "/nonexistent/dir/p.h"],
        "cannot write /nonexistent/dir/p.h",
    );
}

/// Mutated files (flipped bytes, truncations) through every subcommand:
/// each run ends with exit code 0 or 1, never a panic or a signal.
#[test]
fn mutated_files_never_crash_the_command() {
    use utree::rng::{rng_from_seed, RngExt};
    let d = dir("mutated");
    let p = saved_tree(&d);
    let text = std::fs::read(&p).unwrap();
    let mut rng = rng_from_seed(17);
    let out = d.join("fuzz.svg");
    let mut runs = 0;
    for case in 0..40 {
        let mut b = text.clone();
        if case % 2 == 0 {
            let i = rng.random_range(0..b.len());
            b[i] ^= 1 << rng.random_range(0..8);
        } else {
            b.truncate(rng.random_range(0..b.len()));
        }
        let f = d.join(format!("fuzz{case}.json"));
        std::fs::write(&f, &b).unwrap();
        let f = f.to_str().unwrap();
        for args in [
            vec!["inspect", f],
            vec!["rules", f, "--all"],
            vec!["dot", f],
            vec!["export", "--lang", "c", f],
            vec!["slice", f, "--x", "x", "--y", "cell", "-o", out.to_str().unwrap()],
        ] {
            let o = utree(&args);
            let code = o.status.code();
            assert!(matches!(code, Some(0) | Some(1)), "{args:?} ended with {code:?}");
            assert!(!String::from_utf8_lossy(&o.stderr).contains("panicked"));
            runs += 1;
        }
    }
    eprintln!("{runs} runs of the command on mutated files");
}

#[test]
fn act_answers_every_observation_line_as_the_policy_does() {
    let d = dir("act");
    let p = saved_tree(&d);
    let tree = toy_tree();
    let mut text = String::from("# x, cell\n");
    let mut want = String::new();
    for i in 0..50 {
        let obs = [i as f64 / 49.0, (i % 5) as f64];
        text += &format!("{}, {}\n", obs[0], obs[1]);
        want += &format!("{}\n", tree.act(&obs).unwrap());
    }
    let obs = d.join("obs.csv");
    std::fs::write(&obs, &text).unwrap();
    assert_eq!(ok(&["act", p.to_str().unwrap(), obs.to_str().unwrap()]), want);
    std::fs::write(&obs, "0.5 7\n").unwrap();
    fails(&["act", p.to_str().unwrap(), obs.to_str().unwrap()], "line 1:");
    std::fs::write(&obs, "0.5\n").unwrap();
    fails(
        &["act", p.to_str().unwrap(), obs.to_str().unwrap()],
        "line 1: 1 values, but the policy observes 2 features (x, cell)",
    );
}

/// A flat table exports too, its discretiser included, and a file of the
/// older layout 6 still reads.
#[test]
fn tables_export_and_layout_6_files_read() {
    let fixtures = concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/fixtures");
    for layout in ["v6", "v7"] {
        let table = format!("{fixtures}/{layout}/frozen-table.json");
        let c = ok(&["export", "--lang", "c", &table, "--name", "lake"]);
        assert!(
            c.contains("static inline uint64_t lake_cell(") && c.contains("#ifndef LAKE_POLICY_H"),
            "{c}"
        );
        let rust = ok(&["export", "--lang", "rust", &table, "--name", "lake"]);
        assert!(
            rust.contains("pub fn lake_visited(obs: &[f64; N_FEATURES]) -> bool"),
            "{rust}"
        );
        let inspect = ok(&["inspect", &format!("{fixtures}/{layout}/tree-checkpoint.json")]);
        assert!(
            inspect.contains(&format!("layout version {}", &layout[1..])),
            "{inspect}"
        );
    }
}

/// A binary checkpoint reads as its JSON form does.
#[test]
fn binary_checkpoints_read_as_their_json() {
    let fixtures = concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/fixtures/v7");
    let json_path = format!("{fixtures}/tree-checkpoint.json");
    let json = std::fs::read_to_string(&json_path).unwrap();
    let learner =
        utree::learn::UTree::<utree::split::AnyCriterion, utree::tree::UnbiasedStore>::from_json(&json).unwrap();
    let d = std::env::temp_dir().join(format!("utree-cli-{}-binary", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    let bin = d.join("checkpoint.bin");
    std::fs::write(&bin, learner.to_bytes().unwrap()).unwrap();
    let bin = bin.to_str().unwrap();
    let inspect = ok(&["inspect", bin]);
    assert!(
        inspect.contains("a U-Tree checkpoint") && inspect.contains("layout version 7"),
        "{inspect}"
    );
    let obs = d.join("obs.txt");
    std::fs::write(&obs, (0..16).map(|s| format!("{s}\n")).collect::<String>()).unwrap();
    let obs = obs.to_str().unwrap();
    assert_eq!(ok(&["act", bin, obs]), ok(&["act", &json_path, obs]));
    std::fs::write(d.join("cut.bin"), &std::fs::read(bin).unwrap()[..40]).unwrap();
    fails(&["inspect", d.join("cut.bin").to_str().unwrap()], "cannot load");
    let _ = std::fs::remove_dir_all(&d);
}
