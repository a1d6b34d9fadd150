//! FrozenLake8x8-v1, slippery (as in Gymnasium): cross a frozen lake from
//! the top-left corner to the goal in the bottom-right one without falling
//! into a hole; the ice moves the walker sideways two times in three.

use utree::env::{Env, EnvSpec, Feature, Step};
use utree::rng::{Rng, RngExt};

/// Gymnasium's 8 x 8 map: `S` start, `F` frozen, `H` hole, `G` goal.
pub const FROZEN_LAKE_8X8: [&str; 8] = [
    "SFFFFFFF", "FFFFFFFF", "FFFHFFFF", "FFFFFHFF", "FFFHFFFF", "FHHFFFHF", "FHFFHFHF", "FFFHFFFG",
];

/// FrozenLake8x8-v1, slippery. Observation: row (0 at the top) and column.
/// Actions: left, down, right, up. A move goes the chosen way, or one of the
/// two perpendicular ways, each with probability 1/3; a move into the
/// border stays put. Reward 1 on reaching the goal (a success); the episode
/// ends at the goal or in a hole, and is truncated after 200 steps. Starts:
/// the top-left corner.
#[derive(Debug, Clone)]
pub struct FrozenLake {
    spec: EnvSpec,
    map: Vec<Vec<u8>>,
    pos: (i64, i64),
    slippery: bool,
    t: u32,
}

/// Steps before the episode is cut.
pub const MAX_STEPS: u32 = 200;

impl Default for FrozenLake {
    fn default() -> Self {
        Self::new()
    }
}

impl FrozenLake {
    /// The slippery 8 x 8 lake.
    pub fn new() -> Self {
        Self::with_slippery(true)
    }

    /// The 8 x 8 lake, slippery or not (`false`: moves go where chosen).
    pub fn with_slippery(slippery: bool) -> Self {
        FrozenLake {
            spec: EnvSpec {
                name: "frozenlake".into(),
                features: vec![
                    Feature::discrete("row", 0, 7).with_unit("cell"),
                    Feature::discrete("col", 0, 7).with_unit("cell"),
                ],
                actions: vec!["left".into(), "down".into(), "right".into(), "up".into()],
            },
            map: FROZEN_LAKE_8X8.iter().map(|r| r.bytes().collect()).collect(),
            pos: (0, 0),
            slippery,
            t: 0,
        }
    }

    /// The tile at `(row, col)`: `b'S'`, `b'F'`, `b'H'` or `b'G'`.
    pub fn tile(&self, row: i64, col: i64) -> u8 {
        self.map[row as usize][col as usize]
    }

    /// The cell a move in direction `d` (0 left, 1 down, 2 right, 3 up)
    /// leads to from `(row, col)`.
    pub fn moved(row: i64, col: i64, d: usize) -> (i64, i64) {
        let (dr, dc) = [(0, -1), (1, 0), (0, 1), (-1, 0)][d % 4];
        ((row + dr).clamp(0, 7), (col + dc).clamp(0, 7))
    }

    /// Write the observation of the current cell (what `reset` and `step`
    /// write): row, column.
    pub fn observe(&self, obs: &mut Vec<f64>) {
        obs.extend_from_slice(&[self.pos.0 as f64, self.pos.1 as f64]);
    }

    /// Place the walker (for tests and replays); the episode's step count
    /// starts over.
    pub fn set_position(&mut self, row: i64, col: i64) {
        self.pos = (row.clamp(0, 7), col.clamp(0, 7));
        self.t = 0;
    }
}

impl Env for FrozenLake {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    fn reset(&mut self, _rng: &mut Rng, obs: &mut Vec<f64>) {
        self.pos = (0, 0);
        self.t = 0;
        self.observe(obs);
    }

    fn step(&mut self, action: usize, rng: &mut Rng, obs: &mut Vec<f64>) -> Step {
        // Gymnasium: the chosen way or one of its two neighbours, each 1/3.
        let d = if self.slippery {
            (action + 3 + rng.random_range(0..3usize)) % 4
        } else {
            action
        };
        self.pos = Self::moved(self.pos.0, self.pos.1, d);
        self.t += 1;
        self.observe(obs);
        match self.tile(self.pos.0, self.pos.1) {
            b'G' => Step::success(1.0),
            b'H' => Step::terminated(0.0),
            _ if self.t >= MAX_STEPS => Step::truncated(0.0),
            _ => Step::running(0.0),
        }
    }
    fn max_episode_steps(&self) -> Option<usize> {
        Some(MAX_STEPS as usize)
    }
}
