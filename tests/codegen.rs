//! The tree as code: the generated Rust builds in a `no_std` crate, and the
//! generated Rust and C, compiled by rustc and the system's C compiler,
//! act as the frozen tree on 100,000 random observations (the C check says
//! when it is skipped for want of a compiler).

mod common;

use common::{random_observations, sands_agent};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use utree::policy::{to_c, to_rust, FrozenTree, Policy};
use utree::prelude::*;
use utree_envs::grid::{GridFootball, Opponents};
use utree_envs::physics::{ObsGroups, PhysicsConfig, PhysicsFootball};

const N_OBS: usize = 100_000;

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("utree-codegen-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The frozen tree's actions for `obs`.
fn tree_actions(t: &FrozenTree, obs: &[Vec<f64>]) -> Vec<u8> {
    obs.iter().map(|o| t.act(o).unwrap() as u8).collect()
}

/// Run `exe` with the observations as little-endian f64 on stdin; it
/// writes one action byte per observation.
fn run(exe: &Path, obs: &[Vec<f64>]) -> Vec<u8> {
    let mut child = Command::new(exe)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let bytes: Vec<u8> = obs.iter().flatten().flat_map(|v| v.to_le_bytes()).collect();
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

/// Check the Rust export of `tree`: it builds as a `no_std` library, and as
/// a program it agrees with the tree on every observation.
fn check_rust(tree: &FrozenTree, obs: &[Vec<f64>], name: &str) -> usize {
    let dir = scratch(name);
    let code = to_rust(tree, "act").unwrap();
    std::fs::write(dir.join("policy.rs"), &code).unwrap();
    // A no_std library around it.
    std::fs::write(dir.join("lib.rs"), "#![no_std]\ninclude!(\"policy.rs\");\n").unwrap();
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
    for row in b.chunks_exact(8 * {n}) {{
        let mut o = [0.0f64; {n}];
        for (i, c) in row.chunks_exact(8).enumerate() {{
            o[i] = f64::from_le_bytes(c.try_into().unwrap());
        }}
        out.push(act(&o) as u8);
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
    let got = run(&dir.join("policy"), obs);
    let want = tree_actions(tree, obs);
    assert_eq!(got.len(), want.len());
    let agree = got.iter().zip(&want).filter(|(a, b)| a == b).count();
    eprintln!(
        "{name}: Rust export, {} bytes, agrees on {agree} of {}",
        code.len(),
        obs.len()
    );
    let _ = std::fs::remove_dir_all(&dir);
    agree
}

/// Check the C export with the system's C compiler; `None` when there is
/// none.
fn check_c(tree: &FrozenTree, obs: &[Vec<f64>], name: &str) -> Option<usize> {
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    if Command::new(&cc).arg("--version").output().is_err() {
        eprintln!("{name}: C export check skipped: no C compiler (`{cc}`) on this machine");
        return None;
    }
    let dir = scratch(&format!("{name}-c"));
    let code = to_c(tree, "utree_act").unwrap();
    std::fs::write(dir.join("policy.h"), &code).unwrap();
    let main = "#include <stdio.h>\n#include \"policy.h\"\n\
        int main(void) {\n  double o[UTREE_ACT_N_FEATURES];\n\
          while (fread(o, sizeof(double), UTREE_ACT_N_FEATURES, stdin) == UTREE_ACT_N_FEATURES) {\n\
            putchar(utree_act(o));\n  }\n  return 0;\n}\n";
    std::fs::write(dir.join("main.c"), main).unwrap();
    let st = Command::new(&cc)
        .args(["-std=c99", "-O2", "-Wall", "-Werror", "-o", "policy", "main.c"])
        .current_dir(&dir)
        .status()
        .unwrap();
    assert!(st.success(), "the generated C does not build");
    let got = run(&dir.join("policy"), obs);
    let want = tree_actions(tree, obs);
    let agree = got.iter().zip(&want).filter(|(a, b)| a == b).count();
    eprintln!(
        "{name}: C export, {} bytes, agrees on {agree} of {}",
        code.len(),
        obs.len()
    );
    let _ = std::fs::remove_dir_all(&dir);
    Some(agree)
}

#[test]
fn generated_code_acts_as_a_grid_tree() {
    let mut env = GridFootball::with_opponents(Opponents::Offender);
    let mut a = sands_agent(&env, 0.01);
    train(&mut env, &mut a, 3000, 5, 100, |_, _, _| {}).unwrap();
    let tree = a.freeze();
    assert!(tree.n_leaves() > 10);
    let obs = random_observations(env.spec(), N_OBS, 21);
    assert_eq!(check_rust(&tree, &obs, "grid"), N_OBS);
    if let Some(agree) = check_c(&tree, &obs, "grid") {
        assert_eq!(agree, N_OBS);
    }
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
    let tree = a.freeze();
    let obs = random_observations(env.spec(), N_OBS, 22);
    assert_eq!(check_rust(&tree, &obs, "physics"), N_OBS);
    if let Some(agree) = check_c(&tree, &obs, "physics") {
        assert_eq!(agree, N_OBS);
    }
}

#[test]
fn a_bad_function_name_is_refused() {
    let env = GridFootball::with_opponents(Opponents::Static);
    let a = sands_agent(&env, 0.01);
    let e = to_rust(&a.freeze(), "1act").unwrap_err();
    assert!(e.to_string().contains("identifier"), "{e}");
    assert!(to_c(&a.freeze(), "act-now").is_err());
}
