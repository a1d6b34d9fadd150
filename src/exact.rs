//! Exact solutions of environments whose model can be enumerated: the
//! reachable states, `Q*` by value iteration, the optimal epsilon-soft policy
//! (the fixed point of SARSA with a fixed epsilon), and exact expected
//! episode lengths of any policy, so that learned results can be reported as
//! a gap to the optimum.
//!
//! Implement [`Model`] for an environment (states, start distribution, and
//! for each state and action the outcomes with probabilities, rewards and
//! terminal flags), then [`Mdp::build`] enumerates the states reachable from
//! the start distribution into a compact transition table.

use crate::error::{Error, Result};
use std::collections::HashMap;

/// One outcome of an action.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Outcome<S> {
    /// Probability.
    pub prob: f64,
    /// Next state (ignored when `terminal`).
    pub next: S,
    /// Reward of the transition.
    pub reward: f64,
    /// Whether the transition ends the episode.
    pub terminal: bool,
}

/// An environment model that can be enumerated.
pub trait Model {
    /// A full state.
    type State: Copy;
    /// Number of actions.
    fn n_actions(&self) -> usize;
    /// The start distribution (probabilities sum to 1).
    fn start_distribution(&self) -> Vec<(Self::State, f64)>;
    /// Append the outcomes of `action` in `state` to `out` (probabilities sum to 1).
    fn outcomes(&self, state: &Self::State, action: usize, out: &mut Vec<Outcome<Self::State>>);
    /// A unique code of a state.
    fn code(&self, state: &Self::State) -> u64;
    /// When codes are dense in `0..n`, `Some(n)` (a table replaces the hash map).
    fn code_space(&self) -> Option<u64> {
        None
    }
    /// The observation an agent sees in `state`.
    fn observe(&self, state: &Self::State, obs: &mut Vec<f64>);
}

/// The exact expected episode length of a policy.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExpectedMoves {
    /// Expected moves from the start distribution.
    pub moves: f64,
    /// `Some(P(T >= cap))` when the policy can loop and was evaluated by
    /// propagation over the capped horizon; `None` when solved exactly.
    pub capped_fraction: Option<f64>,
    /// Upper bound on `P(T > cap)` for a solved policy (Markov's inequality).
    pub tail_bound: f64,
    /// Sweeps (solved) or steps (propagated) made.
    pub sweeps: usize,
}

/// The optimum of an MDP: exact expected moves of the greedy optimal policy
/// and of the optimal epsilon-soft policy.
#[derive(Debug, Clone, PartialEq)]
pub struct Optimum {
    /// `Q*` (states x actions).
    pub q_star: Vec<f64>,
    /// Expected moves of the greedy policy of `Q*` (ties to the lowest action).
    pub greedy_moves: f64,
    /// Expected moves of the optimal epsilon-soft policy.
    pub eps_soft_moves: f64,
    /// The exploration rate of the epsilon-soft policy.
    pub epsilon: f64,
    /// Value-iteration sweeps for `Q*` and for the epsilon-soft fixed point.
    pub sweeps: (usize, usize),
}

/// A policy over the enumerated states.
#[derive(Debug, Clone, PartialEq)]
pub enum Policy {
    /// One action per state.
    Deterministic(Vec<u16>),
    /// With probability `1 - epsilon` the action of the state, otherwise a
    /// uniformly random action.
    EpsilonGreedy {
        /// Greedy action per state.
        greedy: Vec<u16>,
        /// Exploration rate.
        epsilon: f64,
    },
}

/// The enumerated MDP: states reachable from the start distribution and
/// their transitions in compressed rows (one row per state and action;
/// terminal outcomes are folded into the expected reward).
#[derive(Debug, Clone)]
pub struct Mdp<S> {
    /// The reachable states, in discovery order.
    pub states: Vec<S>,
    /// Number of actions.
    pub n_actions: usize,
    /// Start distribution over state indices.
    pub start: Vec<(u32, f64)>,
    row: Vec<u64>,
    next: Vec<u32>,
    prob: Vec<f32>,
    /// Expected immediate reward per (state, action).
    reward: Vec<f64>,
}

impl<S: Copy> Mdp<S> {
    /// Enumerate the states reachable from the start distribution under any
    /// actions (breadth first) and their transitions. Duplicate outcomes
    /// are merged.
    pub fn build<M: Model<State = S>>(model: &M) -> Result<Self> {
        let n_actions = model.n_actions();
        if n_actions == 0 {
            return Err(Error::InvalidSpec("a model needs at least one action".into()));
        }
        enum Index {
            Dense(Vec<u32>),
            Sparse(HashMap<u64, u32>),
        }
        let mut index = match model.code_space() {
            Some(n) if n <= 1 << 30 => Index::Dense(vec![u32::MAX; n as usize]),
            _ => Index::Sparse(HashMap::new()),
        };
        let mut states: Vec<S> = Vec::new();
        let mut intern = |s: S, states: &mut Vec<S>| -> u32 {
            let c = model.code(&s);
            let next_id = states.len() as u32;
            let id = match &mut index {
                Index::Dense(v) => {
                    let e = &mut v[c as usize];
                    if *e == u32::MAX {
                        *e = next_id;
                    }
                    *e
                }
                Index::Sparse(m) => *m.entry(c).or_insert(next_id),
            };
            if id == next_id {
                states.push(s);
            }
            id
        };
        let start: Vec<(u32, f64)> = model
            .start_distribution()
            .into_iter()
            .map(|(s, p)| (intern(s, &mut states), p))
            .collect();
        let mut row = vec![0u64];
        let mut next = Vec::new();
        let mut prob = Vec::new();
        let mut reward = Vec::new();
        let mut outs = Vec::new();
        let mut merged: Vec<(u32, f64)> = Vec::new();
        let mut i = 0;
        while i < states.len() {
            let s = states[i];
            for a in 0..n_actions {
                outs.clear();
                model.outcomes(&s, a, &mut outs);
                let mut r = 0.0;
                merged.clear();
                for o in &outs {
                    r += o.prob * o.reward;
                    if !o.terminal {
                        let id = intern(o.next, &mut states);
                        match merged.iter_mut().find(|(n, _)| *n == id) {
                            Some(e) => e.1 += o.prob,
                            None => merged.push((id, o.prob)),
                        }
                    }
                }
                reward.push(r);
                for &(n, p) in &merged {
                    next.push(n);
                    prob.push(p as f32);
                }
                row.push(next.len() as u64);
            }
            i += 1;
        }
        // Renumber the states in code order: successors of a state differ in
        // a few code digits, so they land close together in memory.
        let codes: Vec<u64> = states.iter().map(|s| model.code(s)).collect();
        let mut perm: Vec<u32> = (0..states.len() as u32).collect();
        perm.sort_unstable_by_key(|&i| codes[i as usize]);
        let mut new_id = vec![0u32; states.len()];
        for (new, &old) in perm.iter().enumerate() {
            new_id[old as usize] = new as u32;
        }
        let mut row2 = Vec::with_capacity(row.len());
        let mut next2 = Vec::with_capacity(next.len());
        let mut prob2 = Vec::with_capacity(prob.len());
        let mut reward2 = Vec::with_capacity(reward.len());
        row2.push(0u64);
        for &old in &perm {
            for a in 0..n_actions {
                let k = old as usize * n_actions + a;
                for j in row[k] as usize..row[k + 1] as usize {
                    next2.push(new_id[next[j] as usize]);
                    prob2.push(prob[j]);
                }
                reward2.push(reward[k]);
                row2.push(next2.len() as u64);
            }
        }
        let states = perm.iter().map(|&i| states[i as usize]).collect();
        let start = start.into_iter().map(|(s, p)| (new_id[s as usize], p)).collect();
        Ok(Mdp {
            states,
            n_actions,
            start,
            row: row2,
            next: next2,
            prob: prob2,
            reward: reward2,
        })
    }

    /// Number of reachable states.
    pub fn n_states(&self) -> usize {
        self.states.len()
    }

    /// Number of stored transitions.
    pub fn n_transitions(&self) -> usize {
        self.next.len()
    }

    #[inline]
    fn q_of(&self, s: usize, a: usize, gamma: f64, v: &[f64]) -> f64 {
        let k = s * self.n_actions + a;
        let (lo, hi) = (self.row[k] as usize, self.row[k + 1] as usize);
        let mut acc = 0.0;
        for j in lo..hi {
            acc += self.prob[j] as f64 * v[self.next[j] as usize];
        }
        self.reward[k] + gamma * acc
    }

    /// Value iteration (Gauss-Seidel in state-code order, which keeps each
    /// state's successors close in memory) for the optimal epsilon-soft policy: the backup of each next state is
    /// `(1 - epsilon) max_b Q(s', b) + epsilon * mean_b Q(s', b)`; `epsilon
    /// = 0` gives `Q*`. Stops when no value moves by more than `tol`.
    /// Returns `Q` (`states x actions`) and the sweeps made.
    pub fn solve(&self, gamma: f64, epsilon: f64, tol: f64, max_sweeps: usize) -> (Vec<f64>, usize) {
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
    ) -> (Vec<f64>, usize) {
        let (n, na) = (self.n_states(), self.n_actions);
        let mut q = vec![0.0; n * na];
        let mut v = match v0 {
            Some(v0) => v0.to_vec(),
            None => vec![0.0f64; n],
        };
        let mut sweeps = 0;
        while sweeps < max_sweeps {
            let mut delta = 0.0f64;
            for s in 0..n {
                let (mut mx, mut sum) = (f64::NEG_INFINITY, 0.0);
                for a in 0..na {
                    let x = self.q_of(s, a, gamma, &v);
                    q[s * na + a] = x;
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
    /// best count as ties.
    pub fn optimum(&self, gamma: f64, epsilon: f64, cap: usize) -> Optimum {
        let (q_star, s1) = self.solve(gamma, 0.0, 1e-12, 10_000);
        let greedy_moves = self
            .expected_moves(&Policy::Deterministic(self.greedy(&q_star, 1e-9)), cap)
            .moves;
        let (qe, s2) = self.solve_from(gamma, epsilon, 1e-12, 10_000, Some(&self.values(&q_star)));
        let soft = Policy::EpsilonGreedy {
            greedy: self.greedy(&qe, 1e-9),
            epsilon,
        };
        let eps_soft_moves = self.expected_moves(&soft, cap).moves;
        Optimum {
            q_star,
            greedy_moves,
            eps_soft_moves,
            epsilon,
            sweeps: (s1, s2),
        }
    }

    /// State values `max_a q(s, a)`.
    pub fn values(&self, q: &[f64]) -> Vec<f64> {
        q.chunks(self.n_actions)
            .map(|r| r.iter().copied().fold(f64::NEG_INFINITY, f64::max))
            .collect()
    }

    /// The greedy policy of `q`: the lowest-index action within `tie_tol` of
    /// the best.
    pub fn greedy(&self, q: &[f64], tie_tol: f64) -> Vec<u16> {
        let na = self.n_actions;
        q.chunks(na)
            .map(|row| {
                let mx = row.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                row.iter().position(|&x| x >= mx - tie_tol).unwrap() as u16
            })
            .collect()
    }

    /// Weight of action `a` in state `s` under `policy`.
    #[inline]
    fn weight(policy: &Policy, s: usize, a: usize, na: usize) -> f64 {
        match policy {
            Policy::Deterministic(act) => (act[s] as usize == a) as u8 as f64,
            Policy::EpsilonGreedy { greedy, epsilon } => {
                epsilon / na as f64 + if greedy[s] as usize == a { 1.0 - epsilon } else { 0.0 }
            }
        }
    }

    /// The states reachable from the start distribution under `policy`.
    fn reachable_under(&self, policy: &Policy) -> Vec<bool> {
        let na = self.n_actions;
        let mut seen = vec![false; self.n_states()];
        let mut stack: Vec<u32> = self.start.iter().map(|&(s, _)| s).collect();
        for &s in &stack {
            seen[s as usize] = true;
        }
        while let Some(s) = stack.pop() {
            let s = s as usize;
            for a in 0..na {
                if Self::weight(policy, s, a, na) == 0.0 {
                    continue;
                }
                let k = s * na + a;
                for j in self.row[k] as usize..self.row[k + 1] as usize {
                    let n = self.next[j] as usize;
                    if !seen[n] {
                        seen[n] = true;
                        stack.push(n as u32);
                    }
                }
            }
        }
        seen
    }

    /// Exact expected number of moves of `policy` from the start
    /// distribution, episodes cut at `cap` moves.
    ///
    /// First the expected steps to termination `M = 1 + P_pi M` are solved
    /// by Gauss-Seidel over the states the policy reaches; when that
    /// converges (the policy terminates from everywhere it goes) the result
    /// is `E[T]`, which equals `E[min(T, cap)]` up to the tail
    /// `E[(T - cap)^+]` (reported as [`ExpectedMoves::tail_bound`]: `P(T >
    /// cap)` is at most `E[T] / cap`, so the tail is tiny for policies that
    /// end in tens of moves). A policy that can loop forever is instead
    /// evaluated by propagating the state distribution for `cap` steps,
    /// which is exact for the capped episodes.
    pub fn expected_moves(&self, policy: &Policy, cap: usize) -> ExpectedMoves {
        let n = self.n_states();
        let na = self.n_actions;
        let reach = self.reachable_under(policy);
        let active: Vec<usize> = (0..n).filter(|&s| reach[s]).collect();
        let mut m = vec![0.0f64; n];
        // Some state needs more than `cap` moves on average (or never ends):
        // the cap matters, so the capped horizon is propagated instead.
        let limit = cap as f64;
        for sweep in 0..20_000 {
            let mut delta = 0.0f64;
            let mut top = 0.0f64;
            for &s in &active {
                let mut acc = 1.0;
                for a in 0..na {
                    let w = Self::weight(policy, s, a, na);
                    if w == 0.0 {
                        continue;
                    }
                    let k = s * na + a;
                    let mut e = 0.0;
                    for j in self.row[k] as usize..self.row[k + 1] as usize {
                        e += self.prob[j] as f64 * m[self.next[j] as usize];
                    }
                    acc += w * e;
                }
                delta = delta.max((acc - m[s]).abs());
                top = top.max(acc);
                m[s] = acc;
            }
            if top > limit {
                break;
            }
            if delta < 1e-11 * top.max(1.0) {
                let moves: f64 = self.start.iter().map(|&(s, p)| p * m[s as usize]).sum();
                return ExpectedMoves {
                    moves,
                    capped_fraction: None,
                    tail_bound: moves / cap as f64,
                    sweeps: sweep + 1,
                };
            }
        }
        let (moves, left) = self.propagate(policy, cap);
        ExpectedMoves {
            moves,
            capped_fraction: Some(left),
            tail_bound: 0.0,
            sweeps: cap,
        }
    }

    /// `sum_{t < cap} P(T > t)` and `P(T >= cap)` by propagating the state
    /// distribution over its support (stops early once the mass is below
    /// `1e-14`).
    fn propagate(&self, policy: &Policy, cap: usize) -> (f64, f64) {
        let n = self.n_states();
        let na = self.n_actions;
        let mut d = vec![0.0f64; n];
        let mut nd = vec![0.0f64; n];
        let mut mark = vec![false; n];
        let mut active: Vec<u32> = Vec::new();
        let mut next_active: Vec<u32> = Vec::new();
        for &(s, p) in &self.start {
            if !mark[s as usize] {
                mark[s as usize] = true;
                active.push(s);
            }
            d[s as usize] += p;
        }
        let mut moves = 0.0;
        let mut mass: f64 = active.iter().map(|&s| d[s as usize]).sum();
        let mut t = 0;
        while t < cap && mass > 1e-14 {
            moves += mass;
            for &s in &active {
                mark[s as usize] = false;
            }
            for &s in &active {
                let s = s as usize;
                let ps = std::mem::replace(&mut d[s], 0.0);
                for a in 0..na {
                    let w = Self::weight(policy, s, a, na) * ps;
                    if w == 0.0 {
                        continue;
                    }
                    let k = s * na + a;
                    for j in self.row[k] as usize..self.row[k + 1] as usize {
                        let ns = self.next[j] as usize;
                        nd[ns] += w * self.prob[j] as f64;
                        if !mark[ns] {
                            mark[ns] = true;
                            next_active.push(ns as u32);
                        }
                    }
                }
            }
            std::mem::swap(&mut d, &mut nd);
            std::mem::swap(&mut active, &mut next_active);
            next_active.clear();
            active.sort_unstable();
            mass = active.iter().map(|&s| d[s as usize]).sum();
            t += 1;
        }
        (moves, if t >= cap { mass } else { 0.0 })
    }

    /// The deterministic policy an agent's greedy action function gives on
    /// every enumerated state.
    pub fn policy_of<M: Model<State = S>>(&self, model: &M, mut act: impl FnMut(&[f64]) -> usize) -> Policy {
        let mut obs = Vec::new();
        Policy::Deterministic(
            self.states
                .iter()
                .map(|s| {
                    obs.clear();
                    model.observe(s, &mut obs);
                    act(&obs) as u16
                })
                .collect(),
        )
    }
}
