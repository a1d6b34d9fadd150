//! The tree as code: the generated Rust builds in a `no_std` crate, and the
//! generated Rust and C, compiled by rustc and the system's C compiler,
//! act as the frozen tree on 100,000 random observations, greedily and in
//! each recorded mode given the same uniform draws; the C header links
//! into a program from two translation units and builds as C++ (the C
//! checks say when they are skipped for want of a compiler).

mod common;

use common::{c_compiler as cc, random_observations, sands_agent};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use utree::policy::{to_c, to_rust, ActMode, FrozenTree, Policy};
use utree::prelude::*;
use utree::tree::LeafId;
use utree_envs::grid::{GridFootball, Opponents};
use utree_envs::physics::{ObsGroups, PhysicsConfig, PhysicsFootball};

const N_OBS: usize = 100_000;

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("utree-codegen-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Observations with two uniform draws each: random ones, and every
/// fiftieth pair at the ends of `[0, 1)`.
fn cases(spec: &EnvSpec, n: usize, seed: u64) -> Vec<(Vec<f64>, f64, f64)> {
    let mut rng = rng_from_seed(seed ^ 0x5eed);
    let below_one = 1.0 - f64::EPSILON / 2.0;
    random_observations(spec, n, seed)
        .into_iter()
        .enumerate()
        .map(|(i, o)| match i % 50 {
            0 => (o, 0.0, below_one),
            1 => (o, below_one, 0.0),
            _ => (o, rng.random(), rng.random()),
        })
        .collect()
}

/// The frozen tree's actions for each case: greedy, and in its mode.
fn tree_actions(t: &FrozenTree, cases: &[(Vec<f64>, f64, f64)]) -> Vec<u8> {
    cases
        .iter()
        .flat_map(|(o, u1, u2)| {
            [
                t.act(o).unwrap() as u8,
                t.act_with_uniforms(o, t.mode(), *u1, *u2).unwrap() as u8,
            ]
        })
        .collect()
}

/// Run `exe` with each case as little-endian f64s (the observation, then
/// the draws) on stdin; it writes two action bytes per case (greedy, in
/// the mode).
fn run(exe: &Path, cases: &[(Vec<f64>, f64, f64)]) -> Vec<u8> {
    let mut child = Command::new(exe)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let bytes: Vec<u8> = cases
        .iter()
        .flat_map(|(o, u1, u2)| {
            o.iter()
                .chain([u1, u2])
                .flat_map(|v| v.to_le_bytes())
                .collect::<Vec<_>>()
        })
        .collect();
    let mut stdin = child.stdin.take().unwrap();
    let writer = std::thread::spawn(move || stdin.write_all(&bytes).unwrap());
    let out = child.wait_with_output().unwrap();
    writer.join().unwrap();
    assert!(out.status.success(), "{exe:?} failed");
    out.stdout
}

fn rustc() -> String {
    std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into())
}

/// How many of the answers agree: `(greedy, in the mode)`.
fn agreement(got: &[u8], want: &[u8]) -> (usize, usize) {
    assert_eq!(got.len(), want.len());
    let pairs = got.chunks(2).zip(want.chunks(2));
    pairs.fold((0, 0), |(g, m), (a, b)| {
        (g + (a[0] == b[0]) as usize, m + (a[1] == b[1]) as usize)
    })
}

/// Check the Rust export of `tree`: it builds as a `no_std` library, and as
/// a program it agrees with the tree on every case, greedily and in the
/// tree's mode.
fn check_rust(tree: &FrozenTree, cases: &[(Vec<f64>, f64, f64)], name: &str) -> (usize, usize) {
    let dir = scratch(name);
    let code = to_rust(tree, "act").unwrap();
    std::fs::write(dir.join("policy.rs"), &code).unwrap();
    // A no_std library around it, warnings as errors.
    std::fs::write(
        dir.join("lib.rs"),
        "#![no_std]\n#![deny(warnings)]\ninclude!(\"policy.rs\");\n",
    )
    .unwrap();
    let st = Command::new(rustc())
        .args(["--edition", "2021", "--crate-type", "lib", "-O", "lib.rs"])
        .current_dir(&dir)
        .status()
        .unwrap();
    assert!(st.success(), "the generated Rust does not build in a no_std crate");
    let n = tree.spec().n_features();
    let main = format!(
        "include!(\"policy.rs\");
use std::io::{{Read, Write}};
fn main() {{
    let mut b = Vec::new();
    std::io::stdin().read_to_end(&mut b).unwrap();
    let mut out = Vec::new();
    for row in b.chunks_exact(8 * ({n} + 2)) {{
        let v: Vec<f64> = row.chunks_exact(8).map(|c| f64::from_le_bytes(c.try_into().unwrap())).collect();
        let mut o = [0.0f64; {n}];
        o.copy_from_slice(&v[..{n}]);
        out.push(act(&o) as u8);
        out.push(act_in_mode(&o, v[{n}], v[{n} + 1]) as u8);
    }}
    std::io::stdout().write_all(&out).unwrap();
}}
"
    );
    std::fs::write(dir.join("main.rs"), main).unwrap();
    let st = Command::new(rustc())
        .args(["--edition", "2021", "-O", "-o", "policy", "main.rs"])
        .current_dir(&dir)
        .status()
        .unwrap();
    assert!(st.success(), "the generated Rust does not build");
    let agree = agreement(&run(&dir.join("policy"), cases), &tree_actions(tree, cases));
    eprintln!(
        "{name}: Rust export, {} bytes, mode {}, agrees on {agree:?} of {}",
        code.len(),
        tree.mode(),
        cases.len()
    );
    let _ = std::fs::remove_dir_all(&dir);
    agree
}

/// The C program of the checks: reads cases, writes two action bytes each.
const C_MAIN: &str = "#include <stdio.h>\n#include \"policy.h\"\n\
    int main(void) {\n  double v[UTREE_ACT_N_FEATURES + 2];\n\
      while (fread(v, sizeof(double), UTREE_ACT_N_FEATURES + 2, stdin) == UTREE_ACT_N_FEATURES + 2) {\n\
        putchar(utree_act(v));\n\
        putchar(utree_act_in_mode(v, v[UTREE_ACT_N_FEATURES], v[UTREE_ACT_N_FEATURES + 1]));\n  }\n  return 0;\n}\n";

/// Check the C export with the system's C compiler; `None` when there is
/// none.
fn check_c(tree: &FrozenTree, cases: &[(Vec<f64>, f64, f64)], name: &str) -> Option<(usize, usize)> {
    let cc = cc()?;
    let dir = scratch(&format!("{name}-c"));
    let code = to_c(tree, "utree_act").unwrap();
    std::fs::write(dir.join("policy.h"), &code).unwrap();
    std::fs::write(dir.join("main.c"), C_MAIN).unwrap();
    let st = Command::new(&cc)
        .args([
            "-std=c99",
            "-O2",
            "-Wall",
            "-Wextra",
            "-pedantic",
            "-Werror",
            "-o",
            "policy",
            "main.c",
        ])
        .current_dir(&dir)
        .status()
        .unwrap();
    assert!(st.success(), "the generated C does not build");
    let agree = agreement(&run(&dir.join("policy"), cases), &tree_actions(tree, cases));
    eprintln!(
        "{name}: C export, {} bytes, mode {}, agrees on {agree:?} of {}",
        code.len(),
        tree.mode(),
        cases.len()
    );
    let _ = std::fs::remove_dir_all(&dir);
    Some(agree)
}

/// A temperature of the order of the leaves' value spreads: softmax draws
/// then pick every action now and then.
fn typical_tau(t: &FrozenTree) -> f64 {
    let spreads: f64 = (0..t.n_leaves() as LeafId)
        .map(|l| {
            let q = TreeView::q(t, l);
            q.iter().fold(f64::MIN, |m, &v| m.max(v)) - q.iter().fold(f64::MAX, |m, &v| m.min(v))
        })
        .sum();
    (spreads / t.n_leaves() as f64).max(1e-3)
}

/// The exports of `tree` in greedy, softmax and epsilon-soft modes agree
/// with the tree on every case.
fn check_modes(tree: &FrozenTree, cases: &[(Vec<f64>, f64, f64)], name: &str) {
    let modes = [
        ActMode::Greedy,
        ActMode::softmax(typical_tau(tree)).unwrap(),
        ActMode::EpsilonSoft { epsilon: 0.1 },
    ];
    for mode in modes {
        let t = tree.clone().with_mode(mode).unwrap();
        let tag = format!("{name}-{}", mode.to_string().split(':').next().unwrap());
        let want = tree_actions(&t, cases);
        if mode.is_stochastic() {
            let differs = want.chunks(2).filter(|p| p[0] != p[1]).count();
            assert!(differs > cases.len() / 50, "{mode}: only {differs} random actions");
        }
        assert_eq!(check_rust(&t, cases, &tag), (cases.len(), cases.len()));
        if let Some(agree) = check_c(&t, cases, &tag) {
            assert_eq!(agree, (cases.len(), cases.len()));
        }
    }
}

#[test]
fn generated_code_acts_as_a_grid_tree() {
    let mut env = GridFootball::with_opponents(Opponents::Offender);
    let mut a = sands_agent(&env, 0.01);
    train(&mut env, &mut a, 3000, 5, 100, |_, _, _| {}).unwrap();
    let tree = a.freeze();
    assert!(tree.n_leaves() > 10);
    check_modes(&tree, &cases(env.spec(), N_OBS, 21), "grid");
}

#[test]
fn generated_code_acts_as_a_physics_tree() {
    let cfg = PhysicsConfig::new(Opponents::Static)
        .obs(ObsGroups::Egocentric)
        .odometry(true);
    let mut env = PhysicsFootball::new(cfg).unwrap();
    let mut p = UTreeParams::new().threshold(0.001);
    p.extensions.initial_bins = 3;
    let mut a: UTree<Sands, UnbiasedStore> =
        UTree::new(env.spec(), p.check().unwrap(), Sands::new(0.1).unwrap()).unwrap();
    train(&mut env, &mut a, 20, 3, 10, |_, _, _| {}).unwrap();
    check_modes(&a.freeze(), &cases(env.spec(), N_OBS, 22), "physics");
}

#[test]
fn the_c_header_links_from_two_translation_units_and_builds_as_cpp() {
    let Some(cc) = cc() else { return };
    let mut env = GridFootball::with_opponents(Opponents::Offender);
    let mut a = sands_agent(&env, 0.01);
    train(&mut env, &mut a, 300, 5, 100, |_, _, _| {}).unwrap();
    let tree = a.freeze().with_mode(ActMode::Softmax { tau: 0.05 }).unwrap();
    let o = random_observations(env.spec(), 1, 23).remove(0);
    let literal = o.iter().map(|v| format!("{v:?}")).collect::<Vec<_>>().join(", ");
    let dir = scratch("two-units");
    std::fs::write(dir.join("policy.h"), to_c(&tree, "utree_act").unwrap()).unwrap();
    // Two units that include the header (one of them twice) and call it.
    std::fs::write(
        dir.join("other.c"),
        "#include \"policy.h\"\n#include \"policy.h\"\n\
         int other_act(const double *o) { return utree_act_in_mode(o, 0.5, 0.5) + utree_act(o); }\n",
    )
    .unwrap();
    std::fs::write(
        dir.join("main.c"),
        format!(
            "#include <stdio.h>\n#include \"policy.h\"\nint other_act(const double *o);\n\
             int main(void) {{\n  double o[UTREE_ACT_N_FEATURES] = {{{literal}}};\n\
               printf(\"%d %d %d\\n\", utree_act(o), utree_act_in_mode(o, 0.5, 0.5), other_act(o));\n  return 0;\n}}\n"
        ),
    )
    .unwrap();
    let st = Command::new(&cc)
        .args([
            "-std=c99",
            "-O2",
            "-Wall",
            "-Wextra",
            "-pedantic",
            "-Werror",
            "-o",
            "two",
            "main.c",
            "other.c",
        ])
        .current_dir(&dir)
        .status()
        .unwrap();
    assert!(st.success(), "two units including the header do not link");
    let out = Command::new(dir.join("two")).output().unwrap();
    let got: Vec<usize> = String::from_utf8(out.stdout)
        .unwrap()
        .split_whitespace()
        .map(|v| v.parse().unwrap())
        .collect();
    let (g, m) = (
        tree.act(&o).unwrap(),
        tree.act_with_uniforms(&o, tree.mode(), 0.5, 0.5).unwrap(),
    );
    assert_eq!(got, vec![g, m, g + m]);
    // The same header from C++, if there is a C++ compiler.
    let cxx = std::env::var("CXX").unwrap_or_else(|_| "c++".into());
    if Command::new(&cxx)
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success())
    {
        std::fs::write(
            dir.join("main.cpp"),
            format!(
                "#include \"policy.h\"\nint main() {{ double o[UTREE_ACT_N_FEATURES] = {{{literal}}}; \
                 return utree_act_in_mode(o, 0.5, 0.5) != {m}; }}\n"
            ),
        )
        .unwrap();
        let st = Command::new(&cxx)
            .args(["-O2", "-Wall", "-Wextra", "-Werror", "-o", "cpp", "main.cpp"])
            .current_dir(&dir)
            .status()
            .unwrap();
        assert!(st.success(), "the header does not build as C++");
        assert!(Command::new(dir.join("cpp")).status().unwrap().success());
    } else {
        eprintln!("C++ check skipped: no C++ compiler (`{cxx}`) on this machine");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_bad_function_name_is_refused() {
    let env = GridFootball::with_opponents(Opponents::Static);
    let a = sands_agent(&env, 0.01);
    let e = to_rust(&a.freeze(), "1act").unwrap_err();
    assert!(e.to_string().contains("identifier"), "{e}");
    assert!(to_c(&a.freeze(), "act-now").is_err());
}
