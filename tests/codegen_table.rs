//! Flat tables as code, and the trees' value and visit entries: the
//! generated C (a header included from two translation units) and Rust,
//! compiled by the system's C compiler and rustc, answer as the frozen
//! policy on 100,000 observations (some outside the nominal bounds): the
//! greedy action, whether the cell was visited (a leaf's visits), and
//! every Q-value, bit for bit.

mod common;

use common::{c_compiler as cc, random_observations};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use utree::policy::{table_to_c, table_to_rust, to_c, FrozenTable, FrozenTree, Policy};
use utree::prelude::*;
use utree::tree::TreeView;
use utree_envs::classic::{CartPole, CliffWalking};

const N_OBS: usize = 100_000;

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("utree-codegen-table-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Run `exe` with the observations as little-endian f64s on stdin.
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

/// What the programs write per observation: the action, a byte of evidence
/// (visited cell, or a leaf's visits > 0), and the Q-values' bytes.
fn expected(p: &dyn Policy, evidence: impl Fn(&[f64]) -> bool, obs: &[Vec<f64>]) -> Vec<u8> {
    let mut out = Vec::new();
    for o in obs {
        out.push(p.act(o).unwrap() as u8);
        out.push(evidence(o) as u8);
        for v in p.action_values(o).unwrap().unwrap() {
            out.extend_from_slice(&v.to_le_bytes());
        }
    }
    out
}

fn compare(got: &[u8], want: &[u8], per: usize, what: &str) {
    assert_eq!(got.len(), want.len(), "{what}: output length");
    let bad = got.chunks(per).zip(want.chunks(per)).filter(|(a, b)| a != b).count();
    eprintln!("{what}: agrees on {} of {}", want.len() / per - bad, want.len() / per);
    assert_eq!(bad, 0, "{what}");
}

/// Build `main.c` and `other.c` (both including `policy.h`, one twice)
/// into one program and run it.
fn c_program(dir: &Path, header: &str, n: usize, a: usize, body: &str, obs: &[Vec<f64>]) -> Option<Vec<u8>> {
    let cc = cc()?;
    std::fs::write(dir.join("policy.h"), header).unwrap();
    std::fs::write(
        dir.join("other.c"),
        "#include \"policy.h\"\n#include \"policy.h\"\nconst double *other_values(const double *o) { return p_values(o); }\n",
    )
    .unwrap();
    let main = format!(
        "#include <stdio.h>\n#include \"policy.h\"\nconst double *other_values(const double *o);\n\
         int main(void) {{\n  double o[{n}];\n  while (fread(o, sizeof(double), {n}, stdin) == {n}) {{\n\
         {body}\n    fwrite(other_values(o), sizeof(double), {a}, stdout);\n  }}\n  return 0;\n}}\n"
    );
    std::fs::write(dir.join("main.c"), main).unwrap();
    let st = Command::new(&cc)
        .args([
            "-std=c99",
            "-O2",
            "-Wall",
            "-Wextra",
            "-pedantic",
            "-Werror",
            "-o",
            "p",
            "main.c",
            "other.c",
        ])
        .current_dir(dir)
        .status()
        .unwrap();
    assert!(st.success(), "the generated C does not build from two units");
    Some(run(&dir.join("p"), obs))
}

fn rust_program(dir: &Path, code: &str, n: usize, body: &str, obs: &[Vec<f64>]) -> Vec<u8> {
    std::fs::write(dir.join("policy.rs"), code).unwrap();
    std::fs::write(
        dir.join("lib.rs"),
        "#![no_std]\n#![deny(warnings)]\ninclude!(\"policy.rs\");\n",
    )
    .unwrap();
    let rustc = std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into());
    let st = Command::new(&rustc)
        .args(["--edition", "2021", "--crate-type", "lib", "-O", "lib.rs"])
        .current_dir(dir)
        .status()
        .unwrap();
    assert!(st.success(), "the generated Rust does not build in a no_std crate");
    let main = format!(
        "include!(\"policy.rs\");\nuse std::io::{{Read, Write}};\nfn main() {{\n    let mut b = Vec::new();\n    std::io::stdin().read_to_end(&mut b).unwrap();\n    let mut out: Vec<u8> = Vec::new();\n    for row in b.chunks_exact(8 * {n}) {{\n        let mut o = [0.0f64; {n}];\n        for (x, c) in o.iter_mut().zip(row.chunks_exact(8)) {{ *x = f64::from_le_bytes(c.try_into().unwrap()); }}\n        {body}\n    }}\n    std::io::stdout().write_all(&out).unwrap();\n}}\n"
    );
    std::fs::write(dir.join("main.rs"), main).unwrap();
    let st = Command::new(&rustc)
        .args(["--edition", "2021", "-O", "-o", "p", "main.rs"])
        .current_dir(dir)
        .status()
        .unwrap();
    assert!(st.success(), "the generated Rust program does not build");
    run(&dir.join("p"), obs)
}

fn learned_table<E: Env>(mut env: E, episodes: usize) -> FrozenTable {
    let params = SarsaParams::default().check().unwrap();
    let mut agent = Sarsa::new(env.spec(), params).unwrap();
    train(&mut env, &mut agent, episodes, 3, 100, |_, _, _| {}).unwrap();
    agent.freeze()
}

fn check_table(t: &FrozenTable, name: &str) {
    let (n, a) = (t.spec().n_features(), t.spec().n_actions());
    let obs = random_observations(t.spec(), N_OBS, 41);
    let want = expected(t, |o| t.visited(o).unwrap(), &obs);
    let unvisited = obs.iter().filter(|o| !t.visited(o).unwrap()).count();
    eprintln!(
        "{name}: {} visited cells; {unvisited} of {N_OBS} observations in unvisited cells",
        t.n_cells()
    );
    assert!(unvisited > 0 && unvisited < N_OBS, "both kinds of cell are tried");
    let dir = scratch(name);
    let c_body = "    putchar(p(o));\n    putchar(p_visited(o));";
    if let Some(got) = c_program(&dir, &table_to_c(t, "p").unwrap(), n, a, c_body, &obs) {
        compare(&got, &want, 2 + 8 * a, &format!("{name}: C table export"));
    }
    let r_body = "out.push(p(&o) as u8); out.push(p_visited(&o) as u8); for v in p_values(&o) { out.extend_from_slice(&v.to_le_bytes()); }";
    let got = rust_program(&dir, &table_to_rust(t, "p").unwrap(), n, r_body, &obs);
    compare(&got, &want, 2 + 8 * a, &format!("{name}: Rust table export"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_continuous_table_exports_with_its_discretiser() {
    check_table(&learned_table(CartPole::new(), 300), "cartpole");
}

#[test]
fn a_discrete_table_exports_with_its_discretiser() {
    check_table(&learned_table(CliffWalking::new(), 100), "cliffwalking");
}

#[test]
fn a_tree_exports_its_values_and_visits() {
    let mut env = CartPole::new();
    let params = UTreeParams::for_budget(200).check().unwrap();
    let mut agent: UTree<Sands, UnbiasedStore> = UTree::new(env.spec(), params, Sands::new(0.1).unwrap()).unwrap();
    train(&mut env, &mut agent, 200, 3, 100, |_, _, _| {}).unwrap();
    let t: FrozenTree = agent.freeze();
    let (n, a) = (t.spec().n_features(), t.spec().n_actions());
    let obs = random_observations(t.spec(), N_OBS, 42);
    let visits = |o: &[f64]| TreeView::visits(&t, t.leaf(o).unwrap()) > 0;
    let want = expected(&t, visits, &obs);
    let dir = scratch("tree");
    let body = "    putchar(p(o));\n    putchar(p_leaf_visits(o) > 0);";
    if let Some(got) = c_program(&dir, &to_c(&t, "p").unwrap(), n, a, body, &obs) {
        compare(
            &got,
            &want,
            2 + 8 * a,
            &format!("tree of {} leaves: C export with values and visits", t.n_leaves()),
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
