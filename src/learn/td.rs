//! The SARSA update both learners (the tree's leaves and the flat table's
//! cells) make on every step: `sarsa_update`, one-step as in the paper, or
//! SARSA(lambda) with eligibility [`Traces`] (an extension beyond the paper,
//! `lambda = 0` by default everywhere).
//!
//! With sparse rewards a one-step backup moves a goal's value back by one
//! state per visit; a trace spreads every TD error over the recently
//! visited `(state, action)` pairs, weighted by `(gamma * lambda)^age`.
//! Traces are *replacing* (a revisited pair is reset to 1, Singh & Sutton
//! 1996) and pairs whose weight falls below [`Traces::CUTOFF`] are dropped,
//! so a step costs `O(log(CUTOFF) / log(gamma * lambda))` updates.

use ndarray::Array2;
use serde::{Deserialize, Serialize};

/// The Q-values a TD update reads and writes, indexed by state (a leaf id
/// of a tree or a row of a table) and action.
pub(crate) trait QValues {
    /// `Q(state, action)`.
    fn q(&self, state: u32, action: usize) -> f64;
    /// Set `Q(state, action)`.
    fn set_q(&mut self, state: u32, action: usize, value: f64);
}

/// A dense table, states x actions.
impl QValues for Array2<f64> {
    #[inline]
    fn q(&self, state: u32, action: usize) -> f64 {
        self[[state as usize, action]]
    }
    #[inline]
    fn set_q(&mut self, state: u32, action: usize, value: f64) {
        self[[state as usize, action]] = value;
    }
}

/// The step sizes of a SARSA update.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct TdParams {
    /// Learning rate.
    pub alpha: f64,
    /// Discount.
    pub gamma: f64,
    /// Trace decay (0: one-step SARSA).
    pub lambda: f64,
}

/// One SARSA step from `(state, action)` with `reward` and the next pair's
/// value `next_q` (0 after a terminal step): the TD error
/// `delta = reward + gamma * next_q - Q(state, action)` moves
/// `Q(state, action)` by `alpha * delta` (one-step SARSA, `lambda = 0`), or
/// every traced pair by `alpha * delta` times its weight, the weights then
/// decaying by `gamma * lambda` (SARSA(lambda), replacing traces). Returns
/// the target `reward + gamma * next_q`.
#[inline]
pub(crate) fn sarsa_update<Q: QValues>(
    q: &mut Q,
    traces: &mut Traces,
    td: TdParams,
    state: u32,
    action: usize,
    reward: f64,
    next_q: f64,
) -> f64 {
    let target = reward + td.gamma * next_q;
    let old = q.q(state, action);
    if td.lambda > 0.0 {
        traces.visit(state, action);
        traces.apply(td.alpha * (target - old), td.gamma * td.lambda, |s, a, d| {
            let v = q.q(s, a);
            q.set_q(s, a, v + d);
        });
    } else {
        q.set_q(state, action, old + td.alpha * (target - old));
    }
    target
}

/// Check `alpha` (learning rate) and `gamma` (discount) ranges.
pub(crate) fn check_td(alpha: f64, gamma: f64) -> crate::Result<()> {
    if !(alpha > 0.0 && alpha <= 1.0) {
        return Err(crate::Error::param(
            "alpha",
            alpha,
            "the learning rate must be in (0, 1]",
        ));
    }
    if !(0.0..=1.0).contains(&gamma) {
        return Err(crate::Error::param(
            "gamma",
            gamma,
            "the discount must be in [0, 1] (1 only for episodes that end: a terminal state or a TimeLimit)",
        ));
    }
    Ok(())
}

/// The traced `(state, action, weight)` triples of one episode. A state is
/// a leaf id of a tree or a row of a table.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Traces {
    items: Vec<(u32, u16, f64)>,
}

impl Traces {
    /// Weight below which a pair is dropped.
    pub const CUTOFF: f64 = 0.01;

    /// Forget all pairs (at the start of an episode).
    pub fn clear(&mut self) {
        self.items.clear();
    }

    /// Number of traced pairs.
    pub fn len(&self) -> usize {
        self.items.len()
    }

    /// Whether no pair is traced.
    pub fn is_empty(&self) -> bool {
        self.items.is_empty()
    }

    /// Mark `(state, action)` as just taken: its weight becomes 1.
    pub fn visit(&mut self, state: u32, action: usize) {
        let a = action as u16;
        match self.items.iter_mut().find(|(s, b, _)| *s == state && *b == a) {
            Some(it) => it.2 = 1.0,
            None => self.items.push((state, a, 1.0)),
        }
    }

    /// Hand `step * weight` to `apply(state, action, dq)` for every traced
    /// pair, then decay the weights by `decay` (`gamma * lambda`) and drop
    /// the pairs below [`Traces::CUTOFF`].
    pub fn apply(&mut self, step: f64, decay: f64, mut apply: impl FnMut(u32, usize, f64)) {
        self.items.retain_mut(|(s, a, e)| {
            apply(*s, *a as usize, step * *e);
            *e *= decay;
            *e >= Self::CUTOFF
        });
    }
}

/// Check a trace-decay parameter.
pub(crate) fn check_lambda(lambda: f64) -> crate::Result<()> {
    if !(0.0..=1.0).contains(&lambda) {
        return Err(crate::Error::param(
            "lambda",
            lambda,
            "the trace decay must be in [0, 1] (0 = one-step SARSA, the paper's)",
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weights_decay_and_replace() {
        let mut t = Traces::default();
        t.visit(3, 1);
        let mut got = Vec::new();
        t.apply(0.5, 0.5, |s, a, d| got.push((s, a, d)));
        assert_eq!(got, vec![(3, 1, 0.5)]);
        t.visit(4, 0);
        got.clear();
        t.apply(1.0, 0.5, |s, a, d| got.push((s, a, d)));
        assert_eq!(got, vec![(3, 1, 0.5), (4, 0, 1.0)]);
        // Revisiting replaces the weight instead of adding to it.
        t.visit(3, 1);
        got.clear();
        t.apply(1.0, 0.5, |s, a, d| got.push((s, a, d)));
        assert_eq!(got, vec![(3, 1, 1.0), (4, 0, 0.5)]);
        // Pairs below the cutoff are dropped.
        for _ in 0..10 {
            t.apply(0.0, 0.5, |_, _, _| {});
        }
        assert!(t.is_empty());
    }

    #[test]
    fn lambda_outside_the_unit_interval_is_rejected() {
        assert!(check_lambda(-0.1).is_err());
        assert!(check_lambda(1.5).is_err());
        assert!(check_lambda(0.9).is_ok());
    }
}
