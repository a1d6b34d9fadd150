//! [`to_rust`]: a frozen tree as `no_std` Rust source.

use super::{arrays, check_name, float_literal, header_lines, list, mode_words};
use crate::error::Result;
use crate::policy::mode::{EXP_CUTOFF, EXP_TAYLOR, LN2_HI, LN2_LO, LOG2_E};
use crate::policy::{ActMode, FrozenTree};
use crate::tree::TreeView;
use std::fmt::Write;

/// The tree as Rust source: constants `N_FEATURES`, `N_ACTIONS`,
/// `N_LEAVES`, `ACTIONS` and `Q_VALUES` (each leaf's Q-values, `N_ACTIONS`
/// per leaf), and
///
/// - `pub fn {name}(obs: &[f64; N_FEATURES]) -> u8`: the greedy action
///   ([`Policy::act`](crate::policy::Policy::act));
/// - `pub fn {name}_leaf(obs: &[f64; N_FEATURES]) -> usize`: the leaf, an
///   index into the rows of `Q_VALUES`;
/// - `{name}_values(obs)`: the leaf's Q-values; `{name}_visits(obs)`: the
///   steps the leaf was visited while learning (`VISITS`);
/// - `pub fn {name}_in_mode(obs: &[f64; N_FEATURES], u1: f64, u2: f64) -> u8`:
///   the action of the tree's recorded [`ActMode`] for the caller's uniform
///   draws in `[0, 1)`, as [`Policy::act_with_uniforms`](crate::policy::Policy::act_with_uniforms)
///   returns it.
///
/// Actions are `u16` for more than 256 of them. Uses `core` only, so it
/// builds in a `#![no_std]` crate.
pub fn to_rust(tree: &FrozenTree, name: &str) -> Result<String> {
    check_name(name)?;
    let spec = TreeView::spec(tree);
    let a = arrays(tree)?;
    let ret = if spec.n_actions() <= 256 { "u8" } else { "u16" };
    let n = a.feature.len();
    let mut out = header_lines(tree, "//");
    let _ = writeln!(
        out,
        "\n/// Number of observation features the policy reads.\npub const N_FEATURES: usize = {};",
        spec.n_features()
    );
    let _ = writeln!(
        out,
        "/// Number of actions.\npub const N_ACTIONS: usize = {};",
        spec.n_actions()
    );
    let _ = writeln!(
        out,
        "/// Number of leaves.\npub const N_LEAVES: usize = {};",
        tree.n_leaves()
    );
    let _ = writeln!(
        out,
        "/// Action names, by the index the policy returns.\npub const ACTIONS: [&str; N_ACTIONS] = [{}];",
        spec.actions
            .iter()
            .map(|a| format!("{a:?}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let _ = writeln!(out, "\nconst LEAF: u16 = u16::MAX;");
    let _ = writeln!(
        out,
        "/// Feature tested by each node (`LEAF` for a leaf).\nstatic FEATURE: [u16; {n}] = [\n{}\n];",
        list(&a.feature, |v| v.to_string())
    );
    let _ = writeln!(
        out,
        "/// Threshold of each node: `obs[FEATURE[i]] <= THRESHOLD[i]` goes left.\nstatic THRESHOLD: [f64; {n}] = [\n{}\n];",
        list(&a.threshold, |v| float_literal(*v))
    );
    let _ = writeln!(
        out,
        "/// Left child of each node (the right child is the next node); a leaf's index.\nstatic LEFT: [u32; {n}] = [\n{}\n];",
        list(&a.left, |v| v.to_string())
    );
    let _ = writeln!(
        out,
        "/// Greedy action of each leaf.\nstatic GREEDY: [{ret}; N_LEAVES] = [\n{}\n];",
        list(&a.greedy, |v| v.to_string())
    );
    let _ = writeln!(
        out,
        "/// Q-values of each leaf (in the units of the returns), `N_ACTIONS` per leaf.\npub static Q_VALUES: [f64; N_LEAVES * N_ACTIONS] = [\n{}\n];",
        list(&a.q, |v| float_literal(*v))
    );
    let _ = writeln!(
        out,
        "/// Steps each leaf was visited while learning (0: a leaf with no evidence of its own).\npub static VISITS: [u64; N_LEAVES] = [\n{}\n];",
        list(&a.visits, |v| v.to_string())
    );
    let _ = write!(
        out,
        "
/// The leaf of `obs` (a NaN feature goes right): its Q-values are
/// `Q_VALUES[leaf * N_ACTIONS..][..N_ACTIONS]`.
pub fn {name}_leaf(obs: &[f64; N_FEATURES]) -> usize {{
    let mut i = 0usize;
    loop {{
        let f = FEATURE[i];
        if f == LEAF {{
            return LEFT[i] as usize;
        }}
        let left = LEFT[i] as usize;
        i = if obs[f as usize] <= THRESHOLD[i] {{ left }} else {{ left + 1 }};
    }}
}}

/// The learned policy's greedy action for `obs`.
pub fn {name}(obs: &[f64; N_FEATURES]) -> {ret} {{
    GREEDY[{name}_leaf(obs)]
}}

/// The `N_ACTIONS` Q-values of `obs`'s leaf.
pub fn {name}_values(obs: &[f64; N_FEATURES]) -> &'static [f64] {{
    &Q_VALUES[{name}_leaf(obs) * N_ACTIONS..][..N_ACTIONS]
}}

/// Steps `obs`'s leaf was visited while learning (0: no evidence of its own).
pub fn {name}_visits(obs: &[f64; N_FEATURES]) -> u64 {{
    VISITS[{name}_leaf(obs)]
}}
"
    );
    out += &mode_fn(tree.mode(), name, ret);
    Ok(out)
}

/// The recorded mode's function (and what it needs).
fn mode_fn(mode: ActMode, name: &str, ret: &str) -> String {
    let doc = format!(
        "/// The action for `obs` in the recorded mode, {}, given two uniform\n\
         /// draws `u1`, `u2` in `[0, 1)` from the caller's generator.",
        mode_words(mode)
    );
    match mode {
        ActMode::Greedy => format!(
            "
{doc}
pub fn {name}_in_mode(obs: &[f64; N_FEATURES], u1: f64, u2: f64) -> {ret} {{
    let _ = (u1, u2);
    {name}(obs)
}}
"
        ),
        ActMode::EpsilonSoft { epsilon } => format!(
            "
/// Probability of a uniformly random action in the recorded mode.
pub const EPSILON: f64 = {};

{doc}
pub fn {name}_in_mode(obs: &[f64; N_FEATURES], u1: f64, u2: f64) -> {ret} {{
    if u1 < EPSILON {{
        let k = (u2 * N_ACTIONS as f64) as usize;
        let k = if k < N_ACTIONS {{ k }} else {{ N_ACTIONS - 1 }};
        return k as {ret};
    }}
    {name}(obs)
}}
",
            float_literal(epsilon)
        ),
        ActMode::Softmax { tau } => {
            let taylor = EXP_TAYLOR.iter().map(|v| float_literal(*v)).collect::<Vec<_>>();
            format!(
                "
/// Temperature of the recorded softmax, in units of the Q-values.
pub const TAU: f64 = {tau};
/// Taylor coefficients `1 / n!`, `n = 13, 12, .., 2`.
const EXP_TAYLOR: [f64; {nt}] = [{taylor}];

/// `e^x` for `x <= 0` in the steps utree takes (0 below {cutoff}).
fn exp_nonpositive(x: f64) -> f64 {{
    if !(x > {cutoff}) {{
        return 0.0;
    }}
    if x >= 0.0 {{
        return 1.0;
    }}
    let scaled = x * {log2e};
    let k = (0.5 - scaled) as u32;
    let kf = k as f64;
    let hi = kf * {ln2hi};
    let lo = kf * {ln2lo};
    let mut r = x + hi;
    r += lo;
    let mut p = EXP_TAYLOR[0];
    let mut j = 1;
    while j < EXP_TAYLOR.len() {{
        p *= r;
        p += EXP_TAYLOR[j];
        j += 1;
    }}
    p *= r;
    p += 1.0;
    p *= r;
    p += 1.0;
    p * f64::from_bits(((1023 - k) as u64) << 52)
}}

{doc}
pub fn {name}_in_mode(obs: &[f64; N_FEATURES], u1: f64, u2: f64) -> {ret} {{
    let _ = u2;
    let row = &Q_VALUES[{name}_leaf(obs) * N_ACTIONS..][..N_ACTIONS];
    let mut m = row[0];
    for &v in &row[1..] {{
        if v > m {{
            m = v;
        }}
    }}
    let mut z = 0.0;
    for &v in row {{
        z += exp_nonpositive((v - m) / TAU);
    }}
    let t = u1 * z;
    let (mut c, mut last) = (0.0, 0);
    for (k, &v) in row.iter().enumerate() {{
        let w = exp_nonpositive((v - m) / TAU);
        c += w;
        if t < c {{
            return k as {ret};
        }}
        if w > 0.0 {{
            last = k;
        }}
    }}
    last as {ret}
}}
",
                tau = float_literal(tau),
                nt = EXP_TAYLOR.len(),
                taylor = taylor.join(", "),
                cutoff = float_literal(EXP_CUTOFF),
                log2e = float_literal(LOG2_E),
                ln2hi = float_literal(LN2_HI),
                ln2lo = float_literal(LN2_LO),
            )
        }
    }
}
