//! Hostile files: every loader, fed mutated saved files (flipped bytes,
//! truncations, numbers replaced by huge, negative or fractional values,
//! fields removed), returns an error or a value that works: never a panic,
//! a hang or an abort. A loaded learner goes on training, a loaded policy
//! acts.
//!
//! The suite runs `UTREE_FUZZ_CASES` cases per mutation kind (default 64);
//! `UTREE_FUZZ_CASES=5000 cargo test --release --test fuzz_load` runs
//! longer.

mod common;

use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};
use serde_json::Value;
use std::sync::OnceLock;
use utree::policy::{Frozen, FrozenTable, FrozenTree, Policy};
use utree::prelude::*;
use utree_envs::grid::{GridFootball, Opponents};

type Tree = UTree<Sands, UnbiasedStore>;

/// The files every case mutates: a tree checkpoint, its frozen policy, a
/// flat SARSA checkpoint and its frozen table (small, so that a case is fast).
fn files() -> &'static [String; 4] {
    static FILES: OnceLock<[String; 4]> = OnceLock::new();
    FILES.get_or_init(|| {
        let mut env = GridFootball::with_opponents(Opponents::Offender);
        let p = UTreeParams::new()
            .capacity(36)
            .min_leaf_samples(24)
            .threshold(0.001)
            .check()
            .unwrap();
        let mut t: Tree = UTree::new(env.spec(), p, Sands::new(0.1).unwrap()).unwrap();
        train(&mut env, &mut t, 150, 3, 50, |_, _, _| {}).unwrap();
        assert!(t.tree().n_leaves() > 3, "the tree split");
        let mut s = Sarsa::new(env.spec(), SarsaParams::new().check().unwrap()).unwrap();
        train(&mut env, &mut s, 60, 3, 50, |_, _, _| {}).unwrap();
        [
            t.to_json().unwrap(),
            t.freeze().to_json().unwrap(),
            s.to_json().unwrap(),
            s.freeze().to_json().unwrap(),
        ]
    })
}

fn cases() -> u32 {
    std::env::var("UTREE_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(64)
}

/// Observations to act on (valid for the grid football's spec).
fn probe_observations() -> Vec<Vec<f64>> {
    let env = GridFootball::with_opponents(Opponents::Offender);
    let mut rng = rng_from_seed(4);
    (0..20)
        .map(|_| {
            let mut o = Vec::new();
            let mut e = env.clone();
            e.reset(&mut rng, &mut o);
            o
        })
        .collect()
}

/// Feed `text` to every loader; whatever loads must work.
fn load_everything(text: &str) {
    let _ = utree::policy::peek(text);
    let obs = probe_observations();
    if let Ok(t) = FrozenTree::from_json(text) {
        for o in &obs {
            let _ = t.act(o);
        }
        let _ = utree::tree::export::to_rules_top(&t, Some(5));
        let _ = utree::policy::to_c(&t, "act");
    }
    if let Ok(t) = FrozenTable::from_json(text) {
        for o in &obs {
            let _ = t.act(o);
        }
    }
    if let Ok(f) = Frozen::from_any_json(text) {
        for o in &obs {
            let _ = f.act(o);
        }
    }
    if let Ok(mut t) = Tree::from_json(text) {
        let mut env = GridFootball::with_opponents(Opponents::Offender);
        train(&mut env, &mut t, 3, 1, 1, |_, _, _| {}).unwrap();
    }
    if let Ok(mut s) = Sarsa::from_json(text) {
        let mut env = GridFootball::with_opponents(Opponents::Offender);
        train(&mut env, &mut s, 3, 1, 1, |_, _, _| {}).unwrap();
    }
}

/// Every number in a JSON value, by its path.
fn number_paths(v: &Value, path: &mut Vec<PathStep>, out: &mut Vec<Vec<PathStep>>) {
    match v {
        Value::Number(_) => out.push(path.clone()),
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                path.push(PathStep::Index(i));
                number_paths(x, path, out);
                path.pop();
            }
        }
        Value::Object(m) => {
            for (k, x) in m {
                path.push(PathStep::Key(k.clone()));
                number_paths(x, path, out);
                path.pop();
            }
        }
        _ => {}
    }
}

#[derive(Clone, Debug)]
enum PathStep {
    Key(String),
    Index(usize),
}

fn at<'a>(v: &'a mut Value, path: &[PathStep]) -> &'a mut Value {
    path.iter().fold(v, |v, s| match s {
        PathStep::Key(k) => &mut v[k.as_str()],
        PathStep::Index(i) => &mut v[*i],
    })
}

/// The values a hostile edit puts in place of a number.
const HOSTILE: [&str; 9] = [
    "1000000000000",
    "18446744073709551615",
    "4294967295",
    "-1",
    "0",
    "0.5",
    "1e308",
    "-1e-310",
    "65535",
];

/// Parse `text`, drop its checksum (so that the validators behind it are
/// reached), let `edit` change it, and load the result.
fn edited(text: &str, edit: impl FnOnce(&mut Value)) {
    let mut v: Value = serde_json::from_str(text).unwrap();
    if let Some(h) = v.get_mut("header").and_then(Value::as_object_mut) {
        h.remove("checksum");
    }
    edit(&mut v);
    load_everything(&v.to_string());
}

fn run(name: &str, strategy: impl Strategy<Value = (usize, u64, u64)>, case: impl Fn(&str, u64, u64)) {
    let mut runner = TestRunner::new(Config {
        cases: cases(),
        failure_persistence: None,
        ..Config::default()
    });
    runner
        .run(&strategy, |(f, a, b)| {
            case(&files()[f], a, b);
            Ok(())
        })
        .unwrap_or_else(|e| panic!("{name}: {e}"));
    eprintln!("{name}: {} cases", cases());
}

#[test]
fn flipped_bytes_are_refused_or_harmless() {
    run("byte flips", (0..4usize, any::<u64>(), 0..8u64), |text, pos, bit| {
        let mut b = text.as_bytes().to_vec();
        let i = (pos % b.len() as u64) as usize;
        b[i] ^= 1 << bit;
        if let Ok(s) = String::from_utf8(b) {
            load_everything(&s);
        }
    });
}

#[test]
fn truncated_files_are_refused() {
    run("truncations", (0..4usize, any::<u64>(), Just(0u64)), |text, pos, _| {
        let cut = (pos % text.len() as u64) as usize;
        if text.is_char_boundary(cut) {
            let s = &text[..cut];
            assert!(Frozen::from_any_json(s).is_err());
            load_everything(s);
        }
    });
}

#[test]
fn hostile_numbers_without_a_checksum_are_refused_or_harmless() {
    run(
        "hostile numbers",
        (0..4usize, any::<u64>(), 0..HOSTILE.len() as u64),
        |text, pick, h| {
            edited(text, |v| {
                let mut paths = Vec::new();
                number_paths(v, &mut Vec::new(), &mut paths);
                let path = &paths[(pick % paths.len() as u64) as usize];
                *at(v, path) = serde_json::from_str(HOSTILE[h as usize]).unwrap();
            });
        },
    );
}

#[test]
fn removed_and_emptied_fields_are_refused_or_harmless() {
    run(
        "removed fields",
        (0..4usize, any::<u64>(), 0..2u64),
        |text, pick, how| {
            edited(text, |v| {
                // Every object key, by path; remove one, or empty its value.
                fn keys(v: &Value, path: &mut Vec<PathStep>, out: &mut Vec<Vec<PathStep>>) {
                    if let Value::Object(m) = v {
                        for (k, x) in m {
                            path.push(PathStep::Key(k.clone()));
                            out.push(path.clone());
                            keys(x, path, out);
                            path.pop();
                        }
                    } else if let Value::Array(a) = v {
                        for (i, x) in a.iter().enumerate().take(3) {
                            path.push(PathStep::Index(i));
                            keys(x, path, out);
                            path.pop();
                        }
                    }
                }
                let mut paths = Vec::new();
                keys(v, &mut Vec::new(), &mut paths);
                let path = &paths[(pick % paths.len() as u64) as usize];
                let (last, parent) = path.split_last().unwrap();
                let parent = at(v, parent);
                if let (PathStep::Key(k), Some(m)) = (last, parent.as_object_mut()) {
                    if how == 0 {
                        m.remove(k);
                    } else if let Some(x) = m.get_mut(k) {
                        *x = match x {
                            Value::Array(_) => Value::Array(vec![]),
                            Value::Object(_) => Value::Object(Default::default()),
                            _ => Value::Null,
                        };
                    }
                }
            });
        },
    );
}

/// A node that is its own child, a back edge to the root, a child index
/// past the arena: refused, not a hang or an abort.
#[test]
fn cyclic_and_dangling_trees_are_refused() {
    for (file, nodes) in [(0, "/body/data/tree/nodes"), (1, "/body/data/nodes")] {
        for (left, right) in [(0u64, 1u64), (1, 2), (u32::MAX as u64 - 1, u32::MAX as u64)] {
            let mut v: Value = serde_json::from_str(&files()[file]).unwrap();
            v["header"].as_object_mut().unwrap().remove("checksum");
            let n = v.pointer_mut(nodes).unwrap().as_array_mut().unwrap();
            let split = n
                .iter_mut()
                .rev()
                .find_map(|x| x.get_mut("Split"))
                .expect("a split node");
            split["left"] = left.into();
            split["right"] = right.into();
            let s = v.to_string();
            assert!(Frozen::from_any_json(&s).is_err(), "children ({left}, {right})");
            load_everything(&s);
        }
    }
}

/// Counts a loader could allocate from (a store's action count and list
/// length, a sample block's dimension and capacity, the tree's capacity)
/// set to 10^12: refused before anything is allocated.
#[test]
fn huge_claimed_counts_are_refused_before_allocating() {
    for path in [
        "/body/data/tree/leaves/0/store/n_actions",
        "/body/data/tree/leaves/0/store/per_action",
        "/body/data/tree/leaves/0/samples/dim",
        "/body/data/tree/leaves/0/samples/cap",
        "/body/data/tree/leaves/0/samples/ncont",
        "/body/data/tree/capacity",
        "/body/data/params/capacity",
    ] {
        let mut v: Value = serde_json::from_str(&files()[0]).unwrap();
        v["header"].as_object_mut().unwrap().remove("checksum");
        *v.pointer_mut(path)
            .unwrap_or_else(|| panic!("{path} in the checkpoint")) = 1_000_000_000_000u64.into();
        let e = Tree::from_json(&v.to_string()).unwrap_err();
        assert!(e.to_string().contains("cannot load"), "{path}: {e}");
    }
}
