//! SANDS, State Abstraction in Nondeterministic Systems (paper eq. 16):
//!
//! `SANDS = max_a sum_i rho_i^a (pi_i(a) - pi(a)) Qhat(S_i, a)`
//!
//! with `pi = softmax(Qhat(S, .) / tau)` and `pi_i = softmax(Qhat(S_i, .) / tau)`
//! over the supported actions, `rho_i^a = m_i^a / m^a` (estimators of the
//! reconstructed section 4.3). The expected gain in return of replacing the
//! leaf's softmax policy by the children's, judged on the greedy action.
//!
//! **Advantage form** (not in the paper, off by default: [`Sands::advantage`]):
//! `max_a sum_i rho_i^a (pi_i(a) - pi(a)) (Qhat(S_i, a) - V_i)` with
//! `V_i = sum_b pi(b) Qhat(S_i, b)`, the value of the leaf's policy on side
//! `i`. Summed over the actions both forms give the same gain, but the
//! paper's per-action term also moves with the level of the values: adding
//! `c` to every `Qhat` adds `c sum_i rho_i^a (pi_i(a) - pi(a))`, which is not
//! zero because the softmax is not linear. Where the values sit far from
//! zero (long discounted tasks with a step cost) that level term can
//! outweigh the real gain, and the max over the actions picks the action
//! where it is largest. The advantage form is invariant to a shift of all
//! values (docs/rules/utree.md defines both forms).

use super::bound::{sands_upper_bounds, MAX_ACTIONS};
use super::{best_supported, softmax_supported, CandidateBatch, CandidateStats, Criterion, Score};
use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};

/// The SANDS criterion (paper eq. 16, see the module doc). `tau`: softmax
/// temperature (**default** 0.1, tuned).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Sands {
    /// Softmax temperature, `> 0`.
    tau: f64,
    /// Score each action's policy change on its advantage over the leaf's
    /// policy on each side, not on its raw value (see the module doc; not in
    /// the paper). **Default** `false`, the paper's eq. 16.
    #[serde(default)]
    pub advantage: bool,
    #[serde(skip)]
    buf: Buf,
}

/// Per-candidate scratch of SANDS and SMGR: the side means and the three
/// softmaxes.
#[derive(Debug, Clone, PartialEq, Default)]
pub(crate) struct Buf {
    pub q: Vec<f64>,
    pub q1: Vec<f64>,
    pub q2: Vec<f64>,
    pub pi: Vec<f64>,
    pub pi1: Vec<f64>,
    pub pi2: Vec<f64>,
    /// Supported set `pi` was computed for (the parent's softmax only
    /// changes with it within one leaf evaluation).
    parent_for: Vec<bool>,
    /// `pi` in `f32` (the first [`MAX_ACTIONS`] actions), for the bounds.
    pi32: [f32; MAX_ACTIONS],
}

impl Buf {
    /// [`Buf::parent`] in `f32`, for the bounds.
    #[inline]
    pub fn parent_f32(&mut self, c: &CandidateStats, tau: f64) -> [f32; MAX_ACTIONS] {
        self.parent(c, tau);
        self.pi32
    }

    /// Forget the cached parent softmax (new leaf).
    pub fn invalidate(&mut self) {
        self.parent_for.clear();
    }

    /// The parent's means and softmax over the candidate's supported actions
    /// (cached: within one leaf evaluation they change only with that set).
    #[inline]
    pub fn parent(&mut self, c: &CandidateStats, tau: f64) -> &[f64] {
        let n = c.n_actions();
        if self.pi.len() != n {
            self.q = vec![0.0; n];
            self.pi = vec![0.0; n];
            self.parent_for.clear();
        }
        let sup = &c.supported[..n];
        // A short loop: this runs once per candidate.
        let same = self.parent_for.len() == n && self.parent_for.iter().zip(sup).all(|(a, b)| a == b);
        if !same {
            for a in 0..n {
                self.q[a] = c.q_parent(a);
            }
            softmax_supported(&self.q, sup, tau, &mut self.pi);
            self.parent_for.clear();
            self.parent_for.extend_from_slice(sup);
            for (o, &p) in self.pi32.iter_mut().zip(&self.pi) {
                *o = p as f32;
            }
        }
        &self.pi
    }

    /// Fill the side means and the three softmaxes of a candidate.
    #[inline]
    pub fn fill(&mut self, c: &CandidateStats, tau: f64) {
        let n = c.n_actions();
        if self.q1.len() != n {
            for v in [&mut self.q1, &mut self.q2, &mut self.pi1, &mut self.pi2] {
                *v = vec![0.0; n];
            }
        }
        for a in 0..n {
            if c.supported[a] {
                self.q1[a] = c.q_left(a);
                self.q2[a] = c.q_right(a);
            }
        }
        self.parent(c, tau);
        softmax_supported(&self.q1, c.supported, tau, &mut self.pi1);
        softmax_supported(&self.q2, c.supported, tau, &mut self.pi2);
    }
}

pub(crate) fn check_tau(tau: f64) -> Result<()> {
    // Below 1e-6 the softmax of sample means (Q-scale numbers) overflows to
    // a one-hot or NaN distribution and no split ever scores.
    if (1e-6..=1e6).contains(&tau) {
        Ok(())
    } else {
        Err(Error::param(
            "tau",
            tau,
            "the softmax temperature must be in [1e-6, 1e6] (e.g. 0.1)",
        ))
    }
}

impl Sands {
    /// The softmax temperature.
    pub fn tau(&self) -> f64 {
        self.tau
    }
    /// SANDS with temperature `tau`.
    pub fn new(tau: f64) -> Result<Self> {
        check_tau(tau)?;
        Ok(Sands {
            tau,
            advantage: false,
            buf: Buf::default(),
        })
    }

    /// The same criterion in its advantage form (`true`) or the paper's
    /// (`false`, the default); see the module doc.
    pub fn with_advantage(mut self, on: bool) -> Self {
        self.advantage = on;
        self
    }

    /// The baselines `(V_1, V_2)` of the two sides: zero in the paper's form,
    /// the leaf policy's value on each side in the advantage form.
    #[inline]
    fn baselines(&self, c: &CandidateStats) -> (f64, f64) {
        if !self.advantage {
            return (0.0, 0.0);
        }
        let b = &self.buf;
        let (mut v1, mut v2) = (0.0, 0.0);
        for a in 0..c.n_actions() {
            if c.supported[a] {
                v1 += b.pi[a] * b.q1[a];
                v2 += b.pi[a] * b.q2[a];
            }
        }
        (v1, v2)
    }

    /// The per-action SANDS term `sum_i rho_i^a (pi_i(a) - pi(a)) (Qhat(S_i, a) - V_i)`
    /// of every action (NaN for unsupported ones; `V_i = 0` in the paper's form).
    pub fn terms(&mut self, c: &CandidateStats) -> Vec<f64> {
        self.buf.invalidate();
        self.buf.fill(c, self.tau);
        let v = self.baselines(c);
        (0..c.n_actions()).map(|a| self.term(c, a, v)).collect()
    }

    #[inline]
    fn term(&self, c: &CandidateStats, a: usize, (v1, v2): (f64, f64)) -> f64 {
        if !c.supported[a] {
            return f64::NAN;
        }
        let r1 = c.rho_left(a);
        let b = &self.buf;
        r1 * (b.pi1[a] - b.pi[a]) * (b.q1[a] - v1) + (1.0 - r1) * (b.pi2[a] - b.pi[a]) * (b.q2[a] - v2)
    }
}

impl Sands {
    /// Default split threshold (tuned on the grid football).
    pub const DEFAULT_THRESHOLD: f64 = 0.01;
}

impl Criterion for Sands {
    fn validate(&self) -> Result<()> {
        check_tau(self.tau)
    }
    fn default_threshold(&self, _store: crate::tree::StoreKind) -> f64 {
        Self::DEFAULT_THRESHOLD
    }
    fn name(&self) -> &'static str {
        "sands"
    }

    fn needs_updates(&self) -> bool {
        false
    }

    fn init(&mut self, _n_actions: usize, _actions: &[u16], _values: &[f64]) {
        self.buf.invalidate();
    }

    fn score(&mut self, c: &CandidateStats) -> Option<Score> {
        self.buf.fill(c, self.tau);
        let v = self.baselines(c);
        best_supported(c, |a| self.term(c, a, v)).map(|(v, a)| Score {
            value: v,
            action: Some(a),
            statistic: v,
        })
    }

    /// The `f32` approximations of the scores plus their error margin
    /// (see `split/bound.rs` for the margin).
    fn upper_bounds(&mut self, batch: &CandidateBatch, out: &mut [f64]) {
        let (buf, tau) = (&mut self.buf, self.tau);
        sands_upper_bounds(batch, |c| buf.parent_f32(c, tau), tau, self.advantage, out);
    }
}
