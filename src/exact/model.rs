//! The model an exact solution needs, and its enumeration into an [`Mdp`].

use super::{Mdp, Rule};
use crate::error::{Error, Result};
use ndarray::Array2;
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
        let mut ends = Vec::new();
        let mut outs = Vec::new();
        let mut merged: Vec<(u32, f64)> = Vec::new();
        let mut i = 0;
        while i < states.len() {
            let s = states[i];
            for a in 0..n_actions {
                outs.clear();
                model.outcomes(&s, a, &mut outs);
                let mut r = 0.0;
                let mut end = false;
                merged.clear();
                for o in &outs {
                    r += o.prob * o.reward;
                    end |= o.terminal && o.prob > 0.0;
                    if !o.terminal {
                        let id = intern(o.next, &mut states);
                        match merged.iter_mut().find(|(n, _)| *n == id) {
                            Some(e) => e.1 += o.prob,
                            None => merged.push((id, o.prob)),
                        }
                    }
                }
                reward.push(r);
                ends.push(end);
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
        let mut ends2 = Vec::with_capacity(ends.len());
        row2.push(0u64);
        for &old in &perm {
            for a in 0..n_actions {
                let k = old as usize * n_actions + a;
                for j in row[k] as usize..row[k + 1] as usize {
                    next2.push(new_id[next[j] as usize]);
                    prob2.push(prob[j]);
                }
                reward2.push(reward[k]);
                ends2.push(ends[k]);
                row2.push(next2.len() as u64);
            }
        }
        let shape = (states.len(), n_actions);
        let reward = Array2::from_shape_vec(shape, reward2).expect("one reward per state and action");
        let ends = Array2::from_shape_vec(shape, ends2).expect("one flag per state and action");
        let states = perm.iter().map(|&i| states[i as usize]).collect();
        let start = start.into_iter().map(|(s, p)| (new_id[s as usize], p)).collect();
        Ok(Mdp {
            states,
            n_actions,
            start,
            row: row2,
            next: next2,
            prob: prob2,
            reward,
            ends,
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

    /// The deterministic policy an agent's greedy action function gives on
    /// every enumerated state.
    pub fn policy_of<M: Model<State = S>>(&self, model: &M, mut act: impl FnMut(&[f64]) -> usize) -> Rule {
        let mut obs = Vec::new();
        Rule::Deterministic(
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
