//! CliffWalking-v0 (Sutton and Barto, example 6.6, as in Gymnasium): walk
//! from the bottom-left corner of a 4 x 12 grid to the bottom-right one
//! without stepping off the cliff between them.

use utree::env::{Env, EnvSpec, Feature, Step};
use utree::rng::Rng;

/// Rows of the grid (row 0 at the top).
pub const ROWS: i64 = 4;
/// Columns of the grid.
pub const COLS: i64 = 12;

/// CliffWalking-v0. Observation: row (0 at the top) and column. Actions:
/// up, right, down, left; a move into the border stays put. Reward -1 every
/// step; a step onto the cliff (row 3, columns 1-10) pays -100 and sends the
/// walker back to the start (3, 0) without ending the episode; reaching the
/// goal (3, 11) ends it (a success). Gymnasium sets no time limit here: the
/// episode is truncated after `max_steps` (default 500) so that a learning
/// loop ends. The optimal return is -13.
#[derive(Debug, Clone)]
pub struct CliffWalking {
    spec: EnvSpec,
    pos: (i64, i64),
    max_steps: u32,
    t: u32,
}

impl Default for CliffWalking {
    fn default() -> Self {
        Self::new()
    }
}

impl CliffWalking {
    /// The task, episodes cut after 500 steps.
    pub fn new() -> Self {
        Self::with_max_steps(500)
    }

    /// The task, episodes cut after `max_steps` steps.
    pub fn with_max_steps(max_steps: u32) -> Self {
        CliffWalking {
            spec: EnvSpec {
                name: "cliffwalking".into(),
                features: vec![
                    Feature::discrete("row", 0, ROWS - 1).with_unit("cell"),
                    Feature::discrete("col", 0, COLS - 1).with_unit("cell"),
                ],
                actions: vec!["up".into(), "right".into(), "down".into(), "left".into()],
            },
            pos: (ROWS - 1, 0),
            max_steps: max_steps.max(1),
            t: 0,
        }
    }

    /// The walker's cell `(row, col)`.
    pub fn position(&self) -> (i64, i64) {
        self.pos
    }

    /// The cell and the reward of `action` (0 up, 1 right, 2 down, 3 left)
    /// from `(row, col)`: a move into the border stays put; a step into the
    /// cliff pays -100 and lands on the start, any other step pays -1.
    pub fn moved((row, col): (i64, i64), action: usize) -> ((i64, i64), f64) {
        let (dr, dc) = [(-1, 0), (0, 1), (1, 0), (0, -1)][action % 4];
        let (r, c) = ((row + dr).clamp(0, ROWS - 1), (col + dc).clamp(0, COLS - 1));
        if r == ROWS - 1 && (1..COLS - 1).contains(&c) {
            ((ROWS - 1, 0), -100.0)
        } else {
            ((r, c), -1.0)
        }
    }

    /// Write the observation of the current cell (what `reset` and `step`
    /// write): row, column.
    pub fn observe(&self, obs: &mut Vec<f64>) {
        obs.extend_from_slice(&[self.pos.0 as f64, self.pos.1 as f64]);
    }

    /// Place the walker (for tests and replays); the episode's step count
    /// starts over.
    pub fn set_position(&mut self, row: i64, col: i64) {
        self.pos = (row.clamp(0, ROWS - 1), col.clamp(0, COLS - 1));
        self.t = 0;
    }
}

impl Env for CliffWalking {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    fn reset(&mut self, _rng: &mut Rng, obs: &mut Vec<f64>) {
        self.pos = (ROWS - 1, 0);
        self.t = 0;
        self.observe(obs);
    }

    fn step(&mut self, action: usize, _rng: &mut Rng, obs: &mut Vec<f64>) -> Step {
        let (pos, reward) = Self::moved(self.pos, action);
        self.pos = pos;
        self.t += 1;
        self.observe(obs);
        if self.pos == (ROWS - 1, COLS - 1) {
            Step::success(reward)
        } else if self.t >= self.max_steps {
            Step::truncated(reward)
        } else {
            Step::running(reward)
        }
    }
    fn max_episode_steps(&self) -> Option<usize> {
        Some(self.max_steps as usize)
    }
}
