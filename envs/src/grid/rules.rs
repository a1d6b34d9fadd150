//! The rules of one step on a full [`GridState`], without randomness: the
//! learner's action is resolved against the opponents' cells at the start of
//! the step, then `O1` moves, then `O2` (docs/rules/grid-football.md,
//! "One step"). The environment and the exact model both step through here.

use super::cell::{Action, Cell, Dir};
use super::opponents::Opponents;
use super::{LEFT_GOAL, RIGHT_GOAL, STEP_REWARD};
use serde::{Deserialize, Serialize};

/// A full grid state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct GridState {
    /// The learner's cell.
    pub learner: Cell,
    /// The ball's cell (the learner's cell when picked).
    pub ball: Cell,
    /// Whether the learner carries the ball.
    pub picked: bool,
    /// Opponent cells `[O1, O2]`.
    pub opp: [Cell; 2],
}

/// The outcome of one deterministic step of [`GridState::apply`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Outcome {
    /// The next state (the pre-goal state when a goal was scored).
    pub state: GridState,
    /// Reward.
    pub reward: f64,
    /// Whether a goal ended the episode.
    pub terminal: bool,
}

impl GridState {
    /// Step 1 of the rules: resolve the learner's action. Returns `Some(reward)`
    /// when the ball entered a goal.
    #[inline]
    pub fn apply_learner(&mut self, action: Action) -> Option<f64> {
        let dir = match action {
            Action::Left => Dir::Left,
            Action::Right => Dir::Right,
            Action::Up => Dir::Up,
            Action::Down => Dir::Down,
            Action::Pick => {
                if !self.picked && self.ball == self.learner {
                    self.picked = true;
                }
                return None;
            }
            Action::Put => {
                self.picked = false;
                return None;
            }
        };
        let t = self.learner.shifted(dir);
        if self.picked && t == LEFT_GOAL {
            return Some(1.0);
        }
        if self.picked && t == RIGHT_GOAL {
            return Some(-1.0);
        }
        if !t.on_field() || t == self.opp[0] || t == self.opp[1] {
            // Blocked; a carried ball falls on the learner's cell.
            self.picked = false;
            return None;
        }
        self.learner = t;
        if self.picked {
            self.ball = t;
        }
        None
    }

    /// Step 2 of the rules: `O1` then `O2` try the moves of random choices
    /// `c1`, `c2`.
    #[inline]
    pub fn apply_opponents(&mut self, kind: Opponents, c1: usize, c2: usize) {
        for (i, c) in [(0usize, c1), (1, c2)] {
            if let Some(d) = kind.dir(c) {
                let t = self.opp[i].shifted(d);
                if t.on_field() && t != self.learner && t != self.opp[1 - i] {
                    self.opp[i] = t;
                }
            }
        }
    }

    /// The whole step for given opponent choices (no randomness).
    #[inline]
    pub fn apply(mut self, action: Action, kind: Opponents, c1: usize, c2: usize) -> Outcome {
        if let Some(r) = self.apply_learner(action) {
            return Outcome {
                state: self,
                reward: r,
                terminal: true,
            };
        }
        self.apply_opponents(kind, c1, c2);
        Outcome {
            state: self,
            reward: STEP_REWARD,
            terminal: false,
        }
    }

    /// Write the nine observation features.
    #[inline]
    pub fn observe(&self, obs: &mut Vec<f64>) {
        let ball = if self.picked { self.learner } else { self.ball };
        obs.extend_from_slice(&[
            self.learner.x as f64,
            self.learner.y as f64,
            ball.x as f64,
            ball.y as f64,
            self.picked as u8 as f64,
            self.opp[0].x as f64,
            self.opp[0].y as f64,
            self.opp[1].x as f64,
            self.opp[1].y as f64,
        ]);
    }
}
