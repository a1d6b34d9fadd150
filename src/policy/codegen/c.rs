//! [`to_c`]: a frozen tree as a C99 header.

use super::{arrays, check_name, float_literal, header_lines, list, mode_words};
use crate::error::Result;
use crate::policy::mode::{EXP_CUTOFF, EXP_TAYLOR, LN2_HI, LN2_LO, LOG2_E};
use crate::policy::{ActMode, FrozenTree};
use crate::tree::TreeView;
use std::fmt::Write;

/// The tree as a C99 header (needs `<stdint.h>` only), with
/// `{NAME}_N_FEATURES`, `{NAME}_N_ACTIONS` and `{NAME}_N_LEAVES` defined,
/// the array `{name}_q` (each leaf's Q-values, `{NAME}_N_ACTIONS` per
/// leaf), and
///
/// - `{name}(const double obs[])`: the greedy action
///   ([`Policy::act`](crate::policy::Policy::act));
/// - `{name}_leaf(const double obs[])`: the leaf, an index into the rows
///   of `{name}_q`;
/// - `{name}_values(const double obs[])`: the leaf's Q-values, and
///   `{name}_leaf_visits(const double obs[])`: the steps it was visited
///   while learning (the array `{name}_visits`; 0: no evidence of its own);
/// - `{name}_in_mode(const double obs[], double u1, double u2)`: the
///   action of the tree's recorded [`ActMode`] for the caller's uniform
///   draws in `[0, 1)`, as [`Policy::act_with_uniforms`](crate::policy::Policy::act_with_uniforms)
///   returns it (built without fused multiply-adds: GCC's `-std=c99` or
///   `-ffp-contract=off`).
///
/// Actions are `uint8_t` (`uint16_t` for more than 256). The header has an
/// include guard and `extern "C"` guards, and defines everything `static`
/// (the functions `static inline`), so that several translation units may
/// include it and link together.
pub fn to_c(tree: &FrozenTree, name: &str) -> Result<String> {
    check_name(name)?;
    let spec = TreeView::spec(tree);
    let a = arrays(tree)?;
    let ret = if spec.n_actions() <= 256 { "uint8_t" } else { "uint16_t" };
    let upper = name.to_ascii_uppercase();
    let n = a.feature.len();
    let mut out = header_lines(tree, "//");
    let _ = writeln!(out, "\n#ifndef {upper}_POLICY_H\n#define {upper}_POLICY_H\n");
    let _ = writeln!(out, "#include <stdint.h>\n");
    let _ = writeln!(out, "#ifdef __cplusplus\nextern \"C\" {{\n#endif\n");
    let _ = writeln!(out, "#define {upper}_N_FEATURES {}", spec.n_features());
    let _ = writeln!(out, "#define {upper}_N_ACTIONS {}", spec.n_actions());
    let _ = writeln!(out, "#define {upper}_N_LEAVES {}", tree.n_leaves());
    let _ = writeln!(
        out,
        "\n/* Feature tested by each node (0xFFFF for a leaf). */\nstatic const uint16_t {name}_feature[{n}] = {{\n{}\n}};",
        list(&a.feature, |v| v.to_string())
    );
    let _ = writeln!(
        out,
        "/* Threshold of each node: obs[feature] <= threshold goes left. */\nstatic const double {name}_threshold[{n}] = {{\n{}\n}};",
        list(&a.threshold, |v| float_literal(*v))
    );
    let _ = writeln!(
        out,
        "/* Left child of each node (the right child is the next node); a leaf's index. */\nstatic const uint32_t {name}_left[{n}] = {{\n{}\n}};",
        list(&a.left, |v| format!("{v}u"))
    );
    let _ = writeln!(
        out,
        "/* Greedy action of each leaf. */\nstatic const {ret} {name}_greedy[{upper}_N_LEAVES] = {{\n{}\n}};",
        list(&a.greedy, |v| format!("{v}u"))
    );
    let _ = writeln!(
        out,
        "/* Q-values of each leaf (in the units of the returns), {upper}_N_ACTIONS per leaf. */\n\
         static const double {name}_q[{upper}_N_LEAVES * {upper}_N_ACTIONS] = {{\n{}\n}};",
        list(&a.q, |v| float_literal(*v))
    );
    let _ = writeln!(
        out,
        "/* Steps each leaf was visited while learning (0: a leaf with no evidence of its own). */\n\
         static const uint64_t {name}_visits[{upper}_N_LEAVES] = {{\n{}\n}};",
        list(&a.visits, |v| format!("{v}ULL"))
    );
    let _ = write!(
        out,
        "
/* The leaf of obs (a NaN feature goes right): its Q-values are
   {name}_q[leaf * {upper}_N_ACTIONS] onwards. */
static inline uint32_t {name}_leaf(const double obs[{upper}_N_FEATURES]) {{
    uint32_t i = 0;
    for (;;) {{
        uint16_t f = {name}_feature[i];
        if (f == 0xFFFFu) {{
            return {name}_left[i];
        }}
        i = obs[f] <= {name}_threshold[i] ? {name}_left[i] : {name}_left[i] + 1u;
    }}
}}

/* The learned policy's greedy action for obs. */
static inline {ret} {name}(const double obs[{upper}_N_FEATURES]) {{
    return {name}_greedy[{name}_leaf(obs)];
}}

/* The {upper}_N_ACTIONS Q-values of obs's leaf. */
static inline const double *{name}_values(const double obs[{upper}_N_FEATURES]) {{
    return {name}_q + (uint64_t){name}_leaf(obs) * {upper}_N_ACTIONS;
}}

/* Steps obs's leaf was visited while learning (0: no evidence of its own). */
static inline uint64_t {name}_leaf_visits(const double obs[{upper}_N_FEATURES]) {{
    return {name}_visits[{name}_leaf(obs)];
}}
"
    );
    out += &mode_fn(tree.mode(), name, &upper, ret);
    let _ = write!(
        out,
        "\n#ifdef __cplusplus\n}}\n#endif\n\n#endif /* {upper}_POLICY_H */\n"
    );
    Ok(out)
}

/// The recorded mode's function (and what it needs).
fn mode_fn(mode: ActMode, name: &str, upper: &str, ret: &str) -> String {
    let doc = format!(
        "/* The action for obs in the recorded mode, {},\n   given two uniform draws u1, u2 in [0, 1) from the caller's generator. */",
        mode_words(mode)
    );
    let sig = format!("static inline {ret} {name}_in_mode(const double obs[{upper}_N_FEATURES], double u1, double u2)");
    match mode {
        ActMode::Greedy => format!(
            "
{doc}
{sig} {{
    (void)u1;
    (void)u2;
    return {name}(obs);
}}
"
        ),
        ActMode::EpsilonSoft { epsilon } => format!(
            "
/* Probability of a uniformly random action in the recorded mode. */
#define {upper}_EPSILON {eps}

{doc}
{sig} {{
    if (u1 < {upper}_EPSILON) {{
        double x = u2 * (double){upper}_N_ACTIONS;
        if (!(x > 0.0)) {{
            return 0;
        }}
        if (x >= (double)({upper}_N_ACTIONS - 1)) {{
            return ({ret})({upper}_N_ACTIONS - 1);
        }}
        return ({ret})(uint32_t)x;
    }}
    return {name}(obs);
}}
",
            eps = float_literal(epsilon)
        ),
        ActMode::Softmax { tau } => {
            let taylor = EXP_TAYLOR.iter().map(|v| float_literal(*v)).collect::<Vec<_>>();
            format!(
                "
/* Temperature of the recorded softmax, in units of the Q-values. */
#define {upper}_TAU {tau}

/* Taylor coefficients 1 / n!, n = 13, 12, .., 2. */
static const double {name}_exp_taylor[{nt}] = {{{taylor}}};

/* e^x for x <= 0 in the steps utree takes (0 below {cutoff}); one
   operation per statement, to be built without fused multiply-adds. */
static inline double {name}_exp_nonpositive(double x) {{
    if (!(x > {cutoff})) {{
        return 0.0;
    }}
    if (x >= 0.0) {{
        return 1.0;
    }}
    double scaled = x * {log2e};
    uint32_t k = (uint32_t)(0.5 - scaled);
    double kf = (double)k;
    double hi = kf * {ln2hi};
    double lo = kf * {ln2lo};
    double r = x + hi;
    r = r + lo;
    double p = {name}_exp_taylor[0];
    for (int j = 1; j < {nt}; j++) {{
        p = p * r;
        p = p + {name}_exp_taylor[j];
    }}
    p = p * r;
    p = p + 1.0;
    p = p * r;
    p = p + 1.0;
    /* 2^-k, exact (k <= 1021). */
    double s = 1.0;
    double f = 0.5;
    for (uint32_t b = k; b != 0u; b >>= 1) {{
        if (b & 1u) {{
            s = s * f;
        }}
        f = f * f;
    }}
    return p * s;
}}

{doc}
{sig} {{
    (void)u2;
    const double *row = {name}_q + (uint32_t){name}_leaf(obs) * (uint32_t){upper}_N_ACTIONS;
    double m = row[0];
    for (uint32_t k = 1; k < {upper}_N_ACTIONS; k++) {{
        if (row[k] > m) {{
            m = row[k];
        }}
    }}
    double z = 0.0;
    for (uint32_t k = 0; k < {upper}_N_ACTIONS; k++) {{
        z = z + {name}_exp_nonpositive((row[k] - m) / {upper}_TAU);
    }}
    double t = u1 * z;
    double c = 0.0;
    uint32_t last = 0;
    for (uint32_t k = 0; k < {upper}_N_ACTIONS; k++) {{
        double w = {name}_exp_nonpositive((row[k] - m) / {upper}_TAU);
        c = c + w;
        if (t < c) {{
            return ({ret})k;
        }}
        if (w > 0.0) {{
            last = k;
        }}
    }}
    return ({ret})last;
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
