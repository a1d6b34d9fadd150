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

//!
//! | file | what |
//! |---|---|
//! | `model.rs` | [`Model`], [`Outcome`], [`Mdp::build`] |
//! | `solve.rs` | value iteration: `Q*`, the optimal epsilon-soft values, [`Mdp::optimum`] |
//! | `moves.rs` | exact expected episode lengths of a [`Rule`] |

mod model;
mod moves;
mod solve;

pub use model::{Model, Outcome};

use ndarray::Array2;

/// The exact expected episode length of a policy.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExpectedMoves {
    /// Expected moves from the start distribution.
    pub moves: f64,
    /// Probability that an episode enters a state from which the policy can
    /// never end it (such an episode runs to the cap); when propagated, the
    /// probability that it does so within the cap.
    pub never_ends: f64,
    /// `Some(P(T >= cap))` when evaluated by propagation over the capped
    /// horizon; `None` when solved.
    pub capped_fraction: Option<f64>,
    /// For a solved policy, an upper bound on how many moves the cap would
    /// cut from the episodes that end after it (from the fourth moment of
    /// the time to leave the live states, see [`Mdp::expected_moves`]); `0`
    /// when propagated.
    pub tail_bound: f64,
    /// Gauss-Seidel sweeps (solved) or propagation steps made.
    pub sweeps: usize,
}

/// The optimum of an MDP: exact expected moves of the greedy optimal policy
/// and of the optimal epsilon-soft policy.
#[derive(Debug, Clone, PartialEq)]
pub struct Optimum {
    /// `Q*` (states x actions).
    pub q_star: Array2<f64>,
    /// Expected moves of the greedy policy of `Q*` (ties to the lowest action).
    pub greedy_moves: f64,
    /// Expected moves of the optimal epsilon-soft policy.
    pub eps_soft_moves: f64,
    /// The exploration rate of the epsilon-soft policy.
    pub epsilon: f64,
    /// Value-iteration sweeps for `Q*` and for the epsilon-soft fixed point.
    pub sweeps: (usize, usize),
}

/// A decision rule over the enumerated states (how an action is chosen in
/// each state): deterministic, or epsilon-greedy around one action per state.
#[derive(Debug, Clone, PartialEq)]
pub enum Rule {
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
    /// Expected immediate reward, states x actions.
    reward: Array2<f64>,
    /// Whether (state, action) can end the episode (a terminal outcome of
    /// positive probability), states x actions.
    ends: Array2<bool>,
}
