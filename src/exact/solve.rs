//! Value iteration on an enumerated [`Mdp`]: `Q*` and the fixed point of
//! SARSA with a fixed epsilon.

use super::{Mdp, Optimum, Rule};
use ndarray::Array2;

impl<S: Copy> Mdp<S> {
    /// `Q(s, a)` backed up from the state values `v`, `reward` being the
    /// expected immediate reward of `(s, a)`.
    #[inline]
    fn q_of(&self, s: usize, a: usize, reward: f64, gamma: f64, v: &[f64]) -> f64 {
        let k = s * self.n_actions + a;
        let (lo, hi) = (self.row[k] as usize, self.row[k + 1] as usize);
        let mut acc = 0.0;
        for j in lo..hi {
            acc += self.prob[j] as f64 * v[self.next[j] as usize];
        }
        reward + gamma * acc
    }

    /// Value iteration (Gauss-Seidel in state-code order, which keeps each
    /// state's successors close in memory) for the optimal epsilon-soft policy: the backup of each next state is
    /// `(1 - epsilon) max_b Q(s', b) + epsilon * mean_b Q(s', b)`; `epsilon
    /// = 0` gives `Q*`. Stops when no value moves by more than `tol`.
    /// Returns `Q` (`states x actions`) and the sweeps made.
    pub fn solve(&self, gamma: f64, epsilon: f64, tol: f64, max_sweeps: usize) -> (Array2<f64>, usize) {
        self.solve_from(gamma, epsilon, tol, max_sweeps, None)
    }

    /// [`Mdp::solve`] warm-started from the state values `v0` (for instance
    /// `max_a Q*` when solving for an epsilon-soft policy).
    pub fn solve_from(
        &self,
        gamma: f64,
        epsilon: f64,
        tol: f64,
        max_sweeps: usize,
        v0: Option<&[f64]>,
    ) -> (Array2<f64>, usize) {
        let (n, na) = (self.n_states(), self.n_actions);
        let mut q = Array2::zeros((n, na));
        let mut v = match v0 {
            Some(v0) => v0.to_vec(),
            None => vec![0.0f64; n],
        };
        let mut sweeps = 0;
        while sweeps < max_sweeps {
            let mut delta = 0.0f64;
            for (s, (qs, rs)) in q.outer_iter_mut().zip(self.reward.outer_iter()).enumerate() {
                // Rows of standard-layout arrays: plain slices in the inner loop.
                let qs = qs.into_slice().expect("Q is in standard layout");
                let rs = rs.to_slice().expect("the rewards are in standard layout");
                let (mut mx, mut sum) = (f64::NEG_INFINITY, 0.0);
                for (a, (qa, &r)) in qs.iter_mut().zip(rs).enumerate() {
                    let x = self.q_of(s, a, r, gamma, &v);
                    *qa = x;
                    mx = mx.max(x);
                    sum += x;
                }
                let nv = (1.0 - epsilon) * mx + epsilon * sum / na as f64;
                delta = delta.max((nv - v[s]).abs());
                v[s] = nv;
            }
            sweeps += 1;
            if delta < tol {
                break;
            }
        }
        (q, sweeps)
    }

    /// `Q*`, the optimal epsilon-soft fixed point (warm-started from `Q*`)
    /// and the exact expected moves of both policies, episodes capped at
    /// `cap` moves. Values converge to `1e-12`; actions within `1e-9` of the
    /// best count as ties. `gamma` must be in `[0, 1)` (value iteration
    /// converges only below 1), `epsilon` in `[0, 1]`, `cap` at least 1.
    pub fn optimum(&self, gamma: f64, epsilon: f64, cap: usize) -> crate::Result<Optimum> {
        if !(0.0..1.0).contains(&gamma) {
            return Err(crate::Error::param(
                "gamma",
                gamma,
                "the exact solver needs a discount in [0, 1) (value iteration converges only below 1)",
            ));
        }
        if !(0.0..=1.0).contains(&epsilon) {
            return Err(crate::Error::param("epsilon", epsilon, "must be in [0, 1]"));
        }
        if cap == 0 {
            return Err(crate::Error::param("cap", 0, "episodes need at least one move"));
        }
        let (q_star, s1) = self.solve(gamma, 0.0, 1e-12, 10_000);
        let greedy_moves = self
            .expected_moves(&Rule::Deterministic(self.greedy(&q_star, 1e-9)), cap)
            .moves;
        let (qe, s2) = self.solve_from(gamma, epsilon, 1e-12, 10_000, Some(&self.values(&q_star)));
        let soft = Rule::EpsilonGreedy {
            greedy: self.greedy(&qe, 1e-9),
            epsilon,
        };
        let eps_soft_moves = self.expected_moves(&soft, cap).moves;
        Ok(Optimum {
            q_star,
            greedy_moves,
            eps_soft_moves,
            epsilon,
            sweeps: (s1, s2),
        })
    }

    /// State values `max_a q(s, a)`.
    pub fn values(&self, q: &Array2<f64>) -> Vec<f64> {
        q.rows()
            .into_iter()
            .map(|r| r.iter().copied().fold(f64::NEG_INFINITY, f64::max))
            .collect()
    }

    /// The greedy policy of `q`: the lowest-index action within `tie_tol` of
    /// the best.
    pub fn greedy(&self, q: &Array2<f64>, tie_tol: f64) -> Vec<u16> {
        q.rows()
            .into_iter()
            .map(|row| {
                let mx = row.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                row.iter().position(|&x| x >= mx - tie_tol).unwrap() as u16
            })
            .collect()
    }
}
