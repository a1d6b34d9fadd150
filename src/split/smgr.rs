//! SMGR, SoftMax Gain Ratio (paper eq. 18):
//!
//! `SMGR = max_a [ -pi(a) log pi(a) + sum_i rho_i^a pi_i(a) log pi_i(a) ] / [ -sum_i rho_i log rho_i ]`
//!
//! the reduction of the entropy of the action-selection probabilities, per
//! unit of split information. With the estimators of the reconstructed
//! section 4.3 (the parent's `Qhat` is the sample mean
//! `sum_i rho_i^a Qhat(S_i, a)`), the numerator of each action decomposes as
//! `SANDS_a / tau + pi(a) log Z - sum_i rho_i^a pi_i(a) log Z_i`, and summed
//! over actions with `rho_i^a = rho_i` it is eq. 19:
//! `(1/tau) sum_a SANDS_a + log sum_a prod_i pi_i(a)^rho_i`
//! (both checked numerically in the tests).

use super::bound::smgr_upper_bounds;
use super::sands::{check_tau, Buf};
use super::{best_supported, CandidateBatch, CandidateStats, Criterion, Score};
use crate::error::Result;
use serde::{Deserialize, Serialize};

/// The SMGR criterion (paper eq. 18, see the module doc). `tau`: softmax
/// temperature (**default** 0.03, tuned).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Smgr {
    /// Softmax temperature, `> 0`.
    tau: f64,
    #[serde(skip)]
    buf: Buf,
}

#[inline]
fn plogp(p: f64) -> f64 {
    if p > 0.0 {
        p * p.ln()
    } else {
        0.0
    }
}

impl Smgr {
    /// The softmax temperature.
    pub fn tau(&self) -> f64 {
        self.tau
    }
    /// SMGR with temperature `tau`.
    pub fn new(tau: f64) -> Result<Self> {
        check_tau(tau)?;
        Ok(Smgr {
            tau,
            buf: Buf::default(),
        })
    }

    /// Numerator of eq. 18 for every action (NaN for unsupported ones).
    pub fn numerators(&mut self, c: &CandidateStats) -> Vec<f64> {
        self.buf.invalidate();
        self.buf.fill(c, self.tau);
        (0..c.n_actions()).map(|a| self.numerator(c, a)).collect()
    }

    /// Split information `-sum_i rho_i log rho_i` (natural log).
    pub fn split_info(c: &CandidateStats) -> f64 {
        let r1 = c.rho_left_all();
        -(plogp(r1) + plogp(1.0 - r1))
    }

    #[inline]
    fn numerator(&self, c: &CandidateStats, a: usize) -> f64 {
        if !c.supported[a] {
            return f64::NAN;
        }
        let r1 = c.rho_left(a);
        let b = &self.buf;
        -plogp(b.pi[a]) + r1 * plogp(b.pi1[a]) + (1.0 - r1) * plogp(b.pi2[a])
    }
}

impl Smgr {
    /// Default split threshold (tuned on the grid football).
    pub const DEFAULT_THRESHOLD: f64 = 0.2;
}

impl Criterion for Smgr {
    fn validate(&self) -> Result<()> {
        super::sands::check_tau(self.tau)
    }
    fn default_threshold(&self, _store: crate::tree::StoreKind) -> f64 {
        Self::DEFAULT_THRESHOLD
    }
    fn name(&self) -> &'static str {
        "smgr"
    }

    fn needs_updates(&self) -> bool {
        false
    }

    fn init(&mut self, _n_actions: usize, _actions: &[u16], _values: &[f64]) {
        self.buf.invalidate();
    }

    fn score(&mut self, c: &CandidateStats) -> Option<Score> {
        self.buf.fill(c, self.tau);
        let si = Self::split_info(c);
        if si <= 0.0 {
            return None;
        }
        best_supported(c, |a| self.numerator(c, a)).map(|(v, a)| Score {
            value: v / si,
            action: Some(a),
            statistic: v,
        })
    }

    fn upper_bounds(&mut self, batch: &CandidateBatch, out: &mut [f64]) {
        let (buf, tau) = (&mut self.buf, self.tau);
        smgr_upper_bounds(batch, |c| buf.parent_f32(c, tau), tau, out);
    }
}
