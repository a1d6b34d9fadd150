//! The paper's grid football (section 5), exactly as
//! `shared/spec/grid-football.md` defines it.
//!
//! Cells are `(x, y)` with `x in 1..=7`, `y in 1..=5`; the left goal is at
//! `(0, 3)` (the learner's target, +1), the right goal at `(8, 3)` (-1).
//! The learner plays against two passive opponents; one step resolves the
//! learner's action against the opponents' positions at the start of the
//! step, then moves `O1`, then `O2`.

use rand::RngExt;
use serde::{Deserialize, Serialize};
use utree::env::{Env, EnvSpec, Feature, Status, Step};
use utree::{Error, Result, Rng};

/// Field width in cells (`x in 1..=WIDTH`).
pub const WIDTH: i8 = 7;
/// Field height in cells (`y in 1..=HEIGHT`).
pub const HEIGHT: i8 = 5;
/// Number of field cells.
pub const CELLS: usize = (WIDTH as usize) * (HEIGHT as usize);
/// The learner's target goal (+1).
pub const LEFT_GOAL: Cell = Cell { x: 0, y: 3 };
/// The wrong goal (-1).
pub const RIGHT_GOAL: Cell = Cell { x: 8, y: 3 };
/// Reward of every non-scoring step.
pub const STEP_REWARD: f64 = -0.01;

/// A grid cell.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, PartialOrd, Ord)]
pub struct Cell {
    /// Column, 1..=7 on the field.
    pub x: i8,
    /// Row, 1..=5 on the field.
    pub y: i8,
}

impl Cell {
    /// The cell `(x, y)`.
    pub const fn new(x: i8, y: i8) -> Self {
        Cell { x, y }
    }
    /// Whether the cell is on the field (goal cells are not).
    #[inline]
    pub fn on_field(self) -> bool {
        (1..=WIDTH).contains(&self.x) && (1..=HEIGHT).contains(&self.y)
    }
    /// Index `0..35` of a field cell.
    #[inline]
    pub fn index(self) -> usize {
        (self.y as usize - 1) * WIDTH as usize + (self.x as usize - 1)
    }
    /// The field cell of index `i`.
    #[inline]
    pub fn from_index(i: usize) -> Self {
        Cell::new((i % WIDTH as usize) as i8 + 1, (i / WIDTH as usize) as i8 + 1)
    }
    #[inline]
    fn shifted(self, d: Dir) -> Self {
        let (dx, dy) = d.delta();
        Cell::new(self.x + dx, self.y + dy)
    }
}

/// A move direction.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dir {
    /// x - 1
    Left,
    /// x + 1
    Right,
    /// y + 1
    Up,
    /// y - 1
    Down,
}

impl Dir {
    const ALL: [Dir; 4] = [Dir::Left, Dir::Right, Dir::Up, Dir::Down];
    #[inline]
    fn delta(self) -> (i8, i8) {
        match self {
            Dir::Left => (-1, 0),
            Dir::Right => (1, 0),
            Dir::Up => (0, 1),
            Dir::Down => (0, -1),
        }
    }
}

/// The learner's actions, in index order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Action {
    /// 0: x - 1
    Left,
    /// 1: x + 1
    Right,
    /// 2: y + 1
    Up,
    /// 3: y - 1
    Down,
    /// 4: pick a free ball on the learner's cell
    Pick,
    /// 5: put down a picked ball
    Put,
}

impl Action {
    /// All actions in index order.
    pub const ALL: [Action; 6] = [
        Action::Left,
        Action::Right,
        Action::Up,
        Action::Down,
        Action::Pick,
        Action::Put,
    ];
    /// Names, in index order.
    pub const NAMES: [&'static str; 6] = ["Left", "Right", "Up", "Down", "Pick", "Put"];
}

/// How the two opponents move.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, PartialOrd, Ord)]
#[serde(rename_all = "lowercase")]
pub enum Opponents {
    /// Never move.
    Static,
    /// Each step Left or Right, uniformly (each keeps its row).
    Offender,
    /// Each step Left, Right, Up or Down, uniformly.
    Midfielder,
}

impl Opponents {
    /// All kinds.
    pub const ALL: [Opponents; 3] = [Opponents::Static, Opponents::Offender, Opponents::Midfielder];
    /// Number of random choices per opponent per step.
    pub fn choices(self) -> usize {
        match self {
            Opponents::Static => 1,
            Opponents::Offender => 2,
            Opponents::Midfielder => 4,
        }
    }
    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Opponents::Static => "static",
            Opponents::Offender => "offender",
            Opponents::Midfielder => "midfielder",
        }
    }
    /// Parse a lower-case name.
    pub fn parse(s: &str) -> Result<Self> {
        Opponents::ALL
            .into_iter()
            .find(|o| o.name() == s.to_ascii_lowercase())
            .ok_or_else(|| Error::param("opponents", s, "use static, offender or midfielder"))
    }
    /// The direction of random choice `c` (`c < choices()`), `None` = stay.
    #[inline]
    fn dir(self, c: usize) -> Option<Dir> {
        match self {
            Opponents::Static => None,
            Opponents::Offender | Opponents::Midfielder => Some(Dir::ALL[c]),
        }
    }
}

impl std::fmt::Display for Opponents {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Grid football configuration. Defaults: homes `O1 = (3, 2)`, `O2 = (3, 4)`,
/// truncation after 1000 steps.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GridConfig {
    /// Opponent kind.
    pub opponents: Opponents,
    /// Home cells of `O1` and `O2`.
    pub homes: [Cell; 2],
    /// Steps after which an episode is truncated.
    pub max_steps: u32,
}

impl GridConfig {
    /// Default configuration for an opponent kind.
    pub fn new(opponents: Opponents) -> Self {
        GridConfig {
            opponents,
            homes: [Cell::new(3, 2), Cell::new(3, 4)],
            max_steps: 1000,
        }
    }
    /// Set the opponents' home cells.
    pub fn homes(mut self, o1: Cell, o2: Cell) -> Self {
        self.homes = [o1, o2];
        self
    }
    /// Check the homes (distinct field cells) and the step limit.
    pub fn validate(&self) -> Result<()> {
        for (i, h) in self.homes.iter().enumerate() {
            if !h.on_field() {
                return Err(Error::param(
                    "homes",
                    format!("O{} = ({}, {})", i + 1, h.x, h.y),
                    "home cells must be field cells, x in 1..=7 and y in 1..=5",
                ));
            }
        }
        if self.homes[0] == self.homes[1] {
            return Err(Error::param(
                "homes",
                format!("({}, {})", self.homes[0].x, self.homes[0].y),
                "the two homes must differ",
            ));
        }
        if self.max_steps == 0 {
            return Err(Error::param(
                "max_steps",
                0,
                "episodes need at least one step (paper: 1000)",
            ));
        }
        Ok(())
    }
}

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

/// The grid football environment.
#[derive(Debug, Clone)]
pub struct GridFootball {
    cfg: GridConfig,
    spec: EnvSpec,
    state: GridState,
    steps: u32,
    /// The cells a start may use (not an opponent's home), in index order:
    /// `free[..n_free]`, kept so that a reset allocates nothing.
    free: [Cell; CELLS],
    n_free: usize,
}

/// The observation spec for a configuration: the opponents' features span
/// only the cells they can reach (a fixed value for static opponents, their
/// home row for offenders), so a flat table over it has the paper's size.
pub fn grid_spec(cfg: &GridConfig) -> EnvSpec {
    let w = WIDTH as i64;
    let h = HEIGHT as i64;
    let mut features = vec![
        Feature::discrete("learner_x", 1, w).with_unit("cell"),
        Feature::discrete("learner_y", 1, h).with_unit("cell"),
        Feature::discrete("ball_x", 1, w).with_unit("cell"),
        Feature::discrete("ball_y", 1, h).with_unit("cell"),
        Feature::discrete("ball_picked", 0, 1),
    ];
    for (i, home) in cfg.homes.iter().enumerate() {
        let (hx, hy) = (home.x as i64, home.y as i64);
        let (xr, yr) = match cfg.opponents {
            Opponents::Static => ((hx, hx), (hy, hy)),
            Opponents::Offender => ((1, w), (hy, hy)),
            Opponents::Midfielder => ((1, w), (1, h)),
        };
        features.push(Feature::discrete(format!("o{}_x", i + 1), xr.0, xr.1).with_unit("cell"));
        features.push(Feature::discrete(format!("o{}_y", i + 1), yr.0, yr.1).with_unit("cell"));
    }
    EnvSpec {
        name: format!("grid-football-{}", cfg.opponents),
        features,
        actions: Action::NAMES.iter().map(|s| s.to_string()).collect(),
    }
}

impl GridFootball {
    /// A grid football with a checked configuration.
    pub fn new(cfg: GridConfig) -> Result<Self> {
        cfg.validate()?;
        let mut free = [Cell::new(1, 1); CELLS];
        let mut n_free = 0;
        for c in Self::free_cells(&cfg) {
            free[n_free] = c;
            n_free += 1;
        }
        Ok(GridFootball {
            free,
            n_free,
            spec: grid_spec(&cfg),
            state: GridState {
                learner: Cell::new(1, 1),
                ball: Cell::new(1, 1),
                picked: false,
                opp: cfg.homes,
            },
            cfg,
            steps: 0,
        })
    }

    /// Default configuration for `opponents`.
    pub fn with_opponents(opponents: Opponents) -> Self {
        Self::new(GridConfig::new(opponents)).expect("default config is valid")
    }

    /// The configuration.
    pub fn config(&self) -> &GridConfig {
        &self.cfg
    }

    /// The current state.
    pub fn state(&self) -> &GridState {
        &self.state
    }

    /// Set the state (for tests and evaluations); resets the step count.
    pub fn set_state(&mut self, s: GridState) {
        self.state = s;
        self.steps = 0;
    }

    /// The state count as the paper gives it: the flat table's cells plus
    /// the two goal states (2,452 / 120,052 / 3,001,252).
    pub fn paper_state_count(&self) -> u64 {
        let cells: u64 = self.spec.features.iter().map(|f| f.cardinality().unwrap()).product();
        cells + 2
    }

    /// Draw a start state: opponents at home, learner and ball on two
    /// distinct cells not occupied by an opponent, uniformly.
    pub fn sample_start(cfg: &GridConfig, rng: &mut Rng) -> GridState {
        let free: Vec<Cell> = Self::free_cells(cfg).collect();
        Self::start_on(&free, cfg, rng)
    }

    /// The field cells that are no opponent's home, in index order.
    fn free_cells(cfg: &GridConfig) -> impl Iterator<Item = Cell> + '_ {
        (0..CELLS).map(Cell::from_index).filter(|c| !cfg.homes.contains(c))
    }

    /// [`GridFootball::sample_start`] over the free cells `free`.
    #[inline]
    fn start_on(free: &[Cell], cfg: &GridConfig, rng: &mut Rng) -> GridState {
        let li = rng.random_range(0..free.len());
        let mut bi = rng.random_range(0..free.len() - 1);
        if bi >= li {
            bi += 1;
        }
        GridState {
            learner: free[li],
            ball: free[bi],
            picked: false,
            opp: cfg.homes,
        }
    }

    /// All start states (each has probability `1 / len`).
    pub fn start_states(cfg: &GridConfig) -> Vec<GridState> {
        let free: Vec<Cell> = Self::free_cells(cfg).collect();
        let mut v = Vec::new();
        for &l in &free {
            for &b in &free {
                if l != b {
                    v.push(GridState {
                        learner: l,
                        ball: b,
                        picked: false,
                        opp: cfg.homes,
                    });
                }
            }
        }
        v
    }
}

impl Env for GridFootball {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    fn reset(&mut self, rng: &mut Rng, obs: &mut Vec<f64>) {
        self.state = Self::start_on(&self.free[..self.n_free], &self.cfg, rng);
        self.steps = 0;
        self.state.observe(obs);
    }

    fn step(&mut self, action: usize, rng: &mut Rng, obs: &mut Vec<f64>) -> Step {
        let kind = self.cfg.opponents;
        // The state is stepped in a local copy (a few bytes, kept in
        // registers) and written back once: reading fields back from memory
        // right after byte-sized stores to them stalls on store forwarding,
        // which behind a learner's cache-missing stores costs far more than
        // the step itself.
        let mut state = self.state;
        let (reward, terminal) = match state.apply_learner(Action::ALL[action]) {
            Some(r) => (r, true),
            None => {
                // Opponent randomness is drawn only when the opponents move.
                let n = kind.choices();
                let (c1, c2) = if n > 1 {
                    (rng.random_range(0..n), rng.random_range(0..n))
                } else {
                    (0, 0)
                };
                state.apply_opponents(kind, c1, c2);
                (STEP_REWARD, false)
            }
        };
        self.state = state;
        self.steps += 1;
        state.observe(obs);
        let status = if terminal {
            Status::Terminated
        } else if self.steps >= self.cfg.max_steps {
            Status::Truncated
        } else {
            Status::Running
        };
        Step {
            reward,
            status,
            // The learner scored (its own goal and a lost ball are terminal
            // with a negative reward).
            success: terminal && reward > 0.0,
        }
    }
}

/// The grid football as an enumerable [`Model`](utree::exact::Model), for
/// exact solutions.
#[derive(Debug, Clone, Copy)]
pub struct GridModel {
    /// The configuration.
    pub cfg: GridConfig,
}

impl GridModel {
    /// The model of a configuration.
    pub fn new(cfg: GridConfig) -> Result<Self> {
        cfg.validate()?;
        Ok(GridModel { cfg })
    }
}

impl utree::exact::Model for GridModel {
    type State = GridState;

    fn n_actions(&self) -> usize {
        6
    }

    fn start_distribution(&self) -> Vec<(GridState, f64)> {
        let s = GridFootball::start_states(&self.cfg);
        let p = 1.0 / s.len() as f64;
        s.into_iter().map(|s| (s, p)).collect()
    }

    fn outcomes(&self, s: &GridState, action: usize, out: &mut Vec<utree::exact::Outcome<GridState>>) {
        let mut after = *s;
        if let Some(reward) = after.apply_learner(Action::ALL[action]) {
            // A goal does not depend on the opponents' draw.
            out.push(utree::exact::Outcome {
                prob: 1.0,
                next: after,
                reward,
                terminal: true,
            });
            return;
        }
        let kind = self.cfg.opponents;
        let n = kind.choices();
        let p = 1.0 / (n * n) as f64;
        for c1 in 0..n {
            for c2 in 0..n {
                let mut next = after;
                next.apply_opponents(kind, c1, c2);
                out.push(utree::exact::Outcome {
                    prob: p,
                    next,
                    reward: STEP_REWARD,
                    terminal: false,
                });
            }
        }
    }

    fn code(&self, s: &GridState) -> u64 {
        let mut c = s.picked as u64;
        for cell in [s.learner, s.ball, s.opp[0], s.opp[1]] {
            c = c * CELLS as u64 + cell.index() as u64;
        }
        c
    }

    fn code_space(&self) -> Option<u64> {
        Some(2 * (CELLS as u64).pow(4))
    }

    fn observe(&self, s: &GridState, obs: &mut Vec<f64>) {
        s.observe(obs)
    }
}
