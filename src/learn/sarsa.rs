//! The flat baseline: tabular SARSA over a discretised observation
//! ([`Discretizer`]), with the paper's decaying epsilon-greedy schedule.
//! The table is dense when it has at most `dense_limit` cells and a hash
//! map over visited cells otherwise.

use super::discretize::Discretizer;
use super::explore::{epsilon_z_greedy, EpsilonSchedule, Held};
use super::td::{check_lambda, check_td, sarsa_update, QValues, TdParams, Traces};
use crate::checked::Checked;
use crate::env::{EnvSpec, Status, Step};
use crate::error::{Error, Result};
use crate::rng::Rng;
use crate::train::Agent;
use ndarray::Array2;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;

/// SARSA hyper-parameters.
///
/// Defaults (paper, section 5): `alpha = 0.1`, `gamma = 0.95`, epsilon from
/// 0.2 decaying by 0.99999 per episode; `bins = 10` per continuous feature;
/// `dense_limit = 4_000_000` cells; one-step SARSA (`lambda = 0`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SarsaParams {
    /// Learning rate, in `(0, 1]`.
    pub alpha: f64,
    /// Discount, in `[0, 1]`; 1 (no discount) needs episodes that end, by
    /// a terminal state or a time limit ([`TimeLimit`](crate::env::TimeLimit)).
    pub gamma: f64,
    /// Exploration schedule.
    pub epsilon: EpsilonSchedule,
    /// Bins per continuous feature (at least 1).
    pub bins: usize,
    /// Largest table, in cells, that is stored densely (at most
    /// [`MAX_DENSE_CELLS`]); larger tables keep only their visited cells.
    pub dense_limit: u64,
    /// Trace decay of SARSA(lambda), in `[0, 1]`; 0 (the default) is the
    /// paper's one-step SARSA. **Not in the paper**: see [`Traces`](super::Traces).
    #[serde(default)]
    pub lambda: f64,
}

/// The largest `dense_limit`: a dense table of 2^28 cells of 6 actions
/// takes 12 GiB.
pub const MAX_DENSE_CELLS: u64 = 1 << 28;

impl Default for SarsaParams {
    fn default() -> Self {
        SarsaParams {
            alpha: 0.1,
            gamma: 0.95,
            epsilon: EpsilonSchedule::default(),
            bins: 10,
            dense_limit: 4_000_000,
            lambda: 0.0,
        }
    }
}

impl SarsaParams {
    /// Paper defaults.
    pub fn new() -> Self {
        Self::default()
    }
    /// Set the learning rate.
    pub fn alpha(mut self, alpha: f64) -> Self {
        self.alpha = alpha;
        self
    }
    /// Set the discount.
    pub fn gamma(mut self, gamma: f64) -> Self {
        self.gamma = gamma;
        self
    }
    /// Set the exploration schedule.
    pub fn epsilon(mut self, epsilon: EpsilonSchedule) -> Self {
        self.epsilon = epsilon;
        self
    }
    /// Set the bins per continuous feature.
    pub fn bins(mut self, bins: usize) -> Self {
        self.bins = bins;
        self
    }
    /// Set the trace decay (0 = one-step SARSA, the paper's).
    pub fn lambda(mut self, lambda: f64) -> Self {
        self.lambda = lambda;
        self
    }
    /// Validate (the [`Check`](crate::checked::Check) trait's check, callable
    /// without importing it).
    pub fn check(self) -> Result<Checked<Self>> {
        check_td(self.alpha, self.gamma)?;
        check_lambda(self.lambda)?;
        self.epsilon.validate()?;
        if self.dense_limit > MAX_DENSE_CELLS {
            return Err(Error::param(
                "dense_limit",
                self.dense_limit,
                format!("a dense table holds at most {MAX_DENSE_CELLS} cells; larger tables are stored sparsely"),
            ));
        }
        if !(1..=MAX_BINS).contains(&self.bins) {
            return Err(Error::param(
                "bins",
                self.bins,
                format!("use between 1 and {MAX_BINS} bins per continuous feature"),
            ));
        }
        Ok(Checked(self))
    }
}

/// The most bins per continuous feature a flat table takes (the cells of
/// one feature must be countable exactly in a cell index).
pub const MAX_BINS: usize = 1 << 24;

#[derive(Debug, Clone, Serialize, Deserialize)]
enum Table {
    Dense {
        /// Q-values, cells x actions (standard layout: a cell's row is a slice).
        q: Array2<f64>,
        /// One bit per cell (a bit set stays in cache where a `Vec<bool>` would not).
        visited: Vec<u64>,
        n_visited: usize,
    },
    Sparse {
        rows: HashMap<u64, u32>,
        /// Q-values of the visited cells, row after row, in order of first visit.
        q: Vec<f64>,
    },
}

/// Tabular SARSA (the paper's flat baseline). Deserialising one checks
/// that its table fits its spec and bins.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(try_from = "SarsaData")]
pub struct Sarsa {
    pub(super) spec: EnvSpec,
    pub(super) params: Checked<SarsaParams>,
    disc: Discretizer,
    n_actions: usize,
    table: Table,
    eps: f64,
    row: usize,
    #[serde(skip)]
    traces: Traces,
    #[serde(skip)]
    held: Held,
}

/// A [`Sarsa`] as it is read, checked before it becomes one.
#[derive(Deserialize)]
struct SarsaData {
    spec: EnvSpec,
    params: Checked<SarsaParams>,
    disc: Discretizer,
    n_actions: usize,
    table: Table,
    eps: f64,
    row: usize,
}

impl TryFrom<SarsaData> for Sarsa {
    type Error = Error;
    fn try_from(d: SarsaData) -> Result<Self> {
        let m = Sarsa {
            spec: d.spec,
            params: d.params,
            disc: d.disc,
            n_actions: d.n_actions,
            table: d.table,
            eps: d.eps,
            row: d.row,
            traces: Traces::default(),
            held: Held::default(),
        };
        let rows = match &m.table {
            Table::Dense { q, .. } => q.nrows(),
            Table::Sparse { rows, .. } => rows.len().max(1),
        };
        let fits = Discretizer::new(&m.spec, m.params.bins).is_ok_and(|d| d == m.disc)
            && m.table_fits()
            && (0.0..=1.0).contains(&m.eps)
            && m.row < rows
            && (m.disc.cells() <= m.params.dense_limit) == matches!(m.table, Table::Dense { .. });
        let q_max = super::save::max_q(m.params.gamma);
        let beyond = |v: &&f64| !(v.is_finite() && v.abs() <= q_max);
        let bad_q = match &m.table {
            Table::Dense { q, .. } => q.iter().find(beyond),
            Table::Sparse { q, .. } => q.iter().find(beyond),
        };
        if let Some(v) = bad_q {
            return Err(Error::Load(format!(
                "corrupt flat SARSA checkpoint: the Q-value {v} is beyond what rewards within ±{} can return at discount {} (±{q_max:e})",
                crate::env::MAX_REWARD,
                m.params.gamma
            )));
        }
        if !fits {
            return Err(Error::Load(
                "corrupt flat SARSA checkpoint: its table, exploration rate or current cell does not fit its spec and bins"
                    .into(),
            ));
        }
        Ok(m)
    }
}

impl Sarsa {
    /// A new table for `spec`, all Q-values 0.
    pub fn new(spec: &EnvSpec, params: Checked<SarsaParams>) -> Result<Self> {
        let disc = Discretizer::new(spec, params.bins)?;
        let n_actions = spec.n_actions();
        let table = if disc.cells() <= params.dense_limit {
            let cells = disc.cells() as usize;
            // The block is built on the huge-page vector, which it keeps.
            let q = Array2::from_shape_vec((cells, n_actions), crate::mem::filled_vec(cells * n_actions, 0.0))
                .expect("the vector holds cells x actions values");
            Table::Dense {
                q,
                visited: vec![0; cells.div_ceil(64)],
                n_visited: 0,
            }
        } else {
            Table::Sparse {
                rows: HashMap::new(),
                q: Vec::new(),
            }
        };
        Ok(Sarsa {
            spec: spec.clone(),
            eps: params.epsilon.start,
            params,
            disc,
            n_actions,
            table,
            row: 0,
            traces: Traces::default(),
            held: Held::default(),
        })
    }

    /// The discretiser.
    pub fn discretizer(&self) -> &Discretizer {
        &self.disc
    }

    /// Number of cells in the table (the paper's flat state count).
    pub fn table_cells(&self) -> u64 {
        self.disc.cells()
    }

    /// Number of cells visited so far.
    pub fn visited(&self) -> usize {
        match &self.table {
            Table::Dense { n_visited, .. } => *n_visited,
            Table::Sparse { rows, .. } => rows.len(),
        }
    }

    /// Q-values of the cell of `obs` (zeros for a never-visited cell).
    pub fn q_values(&self, obs: &[f64]) -> Vec<f64> {
        let cell = self.disc.index(obs);
        let a = self.n_actions;
        match &self.table {
            Table::Dense { q, .. } => q.row(cell as usize).to_vec(),
            Table::Sparse { rows, q } => match rows.get(&cell) {
                Some(&r) => q[r as usize * a..(r as usize + 1) * a].to_vec(),
                None => vec![0.0; a],
            },
        }
    }

    /// The visited cells, increasing, and their Q-values row after row.
    pub(super) fn visited_rows(&self) -> (Vec<u64>, Vec<f64>) {
        let a = self.n_actions;
        match &self.table {
            Table::Dense { q, visited, .. } => {
                let cells: Vec<u64> = (0..q.nrows() as u64)
                    .filter(|&c| visited[(c / 64) as usize] & (1 << (c % 64)) != 0)
                    .collect();
                let rows = cells.iter().flat_map(|&c| q.row(c as usize).to_vec()).collect();
                (cells, rows)
            }
            Table::Sparse { rows, q } => {
                let mut cells: Vec<(u64, u32)> = rows.iter().map(|(&c, &r)| (c, r)).collect();
                cells.sort_unstable();
                let values = cells
                    .iter()
                    .flat_map(|&(_, r)| q[r as usize * a..(r as usize + 1) * a].iter().copied())
                    .collect();
                (cells.into_iter().map(|(c, _)| c).collect(), values)
            }
        }
    }

    /// Whether the table's arrays have the sizes its spec and bins give
    /// (checked after loading).
    pub(super) fn table_fits(&self) -> bool {
        let cells = self.disc.cells();
        let a = self.n_actions;
        a == self.spec.n_actions()
            && match &self.table {
                Table::Dense { q, visited, n_visited } => {
                    q.nrows() as u64 == cells
                        && q.ncols() == a
                        && visited.len() as u64 == cells.div_ceil(64)
                        && *n_visited == visited.iter().map(|w| w.count_ones() as usize).sum::<usize>()
                }
                Table::Sparse { rows, q } => {
                    q.len() == rows.len() * a && rows.iter().all(|(&c, &r)| c < cells && (r as usize) < rows.len())
                }
            }
    }

    /// The environment spec the table was built for.
    pub fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    /// The parameters.
    pub fn params(&self) -> &SarsaParams {
        &self.params
    }

    /// Row index of a cell, creating it when needed.
    #[inline]
    fn row_of(&mut self, obs: &[f64]) -> usize {
        let cell = self.disc.index(obs);
        match &mut self.table {
            Table::Dense { visited, n_visited, .. } => {
                let c = cell as usize;
                let (word, bit) = (c / 64, 1u64 << (c % 64));
                if visited[word] & bit == 0 {
                    visited[word] |= bit;
                    *n_visited += 1;
                }
                c
            }
            Table::Sparse { rows, q } => {
                let next = rows.len() as u32;
                let r = *rows.entry(cell).or_insert(next);
                if r == next {
                    q.extend(std::iter::repeat_n(0.0, self.n_actions));
                }
                r as usize
            }
        }
    }
}

impl Table {
    /// The Q-values of `row` (a method of the table alone, so that it can be
    /// borrowed beside the agent's other fields).
    #[inline]
    fn row(&self, row: usize, n_actions: usize) -> &[f64] {
        match self {
            Table::Dense { q, .. } => q.row(row).to_slice().expect("the table is in standard layout"),
            Table::Sparse { q, .. } => &q[row * n_actions..(row + 1) * n_actions],
        }
    }
}

/// The sparse table's Q-values as the TD update sees them.
struct Rows<'a> {
    q: &'a mut [f64],
    n_actions: usize,
}

impl QValues for Rows<'_> {
    #[inline]
    fn q(&self, row: u32, action: usize) -> f64 {
        self.q[row as usize * self.n_actions + action]
    }
    #[inline]
    fn set_q(&mut self, row: u32, action: usize, value: f64) {
        self.q[row as usize * self.n_actions + action] = value;
    }
}

impl Agent for Sarsa {
    fn begin_episode(&mut self, obs: &[f64], rng: &mut Rng) -> usize {
        self.traces.clear();
        self.row = self.row_of(obs);
        let q = self.table.row(self.row, self.n_actions);
        self.held.clear();
        epsilon_z_greedy(q, self.eps, self.params.epsilon.hold, &mut self.held, rng)
    }

    fn observe(&mut self, _obs: &[f64], action: usize, step: Step, next_obs: &[f64], rng: &mut Rng) -> usize {
        let terminal = step.status == Status::Terminated;
        let (next_q, next_row, next_action) = if terminal {
            (0.0, self.row, 0)
        } else {
            let nr = self.row_of(next_obs);
            let q = self.table.row(nr, self.n_actions);
            let na = epsilon_z_greedy(q, self.eps, self.params.epsilon.hold, &mut self.held, rng);
            (q[na], nr, na)
        };
        let td = TdParams {
            alpha: self.params.alpha,
            gamma: self.params.gamma,
            lambda: self.params.lambda,
        };
        let (row, traces) = (self.row as u32, &mut self.traces);
        match &mut self.table {
            Table::Dense { q, .. } => sarsa_update(q, traces, td, row, action, step.reward, next_q),
            Table::Sparse { q, .. } => {
                let mut rows = Rows {
                    q,
                    n_actions: self.n_actions,
                };
                sarsa_update(&mut rows, traces, td, row, action, step.reward, next_q)
            }
        };
        self.row = next_row;
        next_action
    }

    fn end_episode(&mut self, _rng: &mut Rng) -> Result<()> {
        self.eps = self.params.epsilon.next(self.eps);
        Ok(())
    }

    fn greedy_action(&self, obs: &[f64]) -> usize {
        let q = self.q_values(obs);
        crate::q::argmax(&q)
    }

    fn size(&self) -> usize {
        self.visited()
    }

    fn epsilon(&self) -> f64 {
        self.eps
    }

    #[inline]
    fn prefetch(&self, next_obs: &[f64]) {
        // The cell's Q row (48 bytes for 6 actions: one or two lines) and, for
        // a dense table, its visited bit.
        let cell = self.disc.index(next_obs) as usize;
        let a = self.n_actions;
        if let Table::Dense { q, visited, .. } = &self.table {
            if cell < q.nrows() {
                let row = q.row(cell);
                crate::mem::prefetch(row.as_ptr());
                crate::mem::prefetch(row.as_ptr().wrapping_add(a - 1));
            }
            if let Some(w) = visited.get(cell / 64) {
                crate::mem::prefetch(w);
            }
        }
    }
}

impl crate::checked::Check for SarsaParams {
    fn check(self) -> Result<Checked<Self>> {
        SarsaParams::check(self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::env::Feature;
    use crate::rng::rng_from_seed;

    fn spec(n_actions: usize) -> EnvSpec {
        EnvSpec {
            name: "t".into(),
            features: vec![Feature::discrete("x", 0, 4), Feature::discrete("y", 0, 2)],
            actions: (0..n_actions).map(|a| format!("a{a}")).collect(),
        }
    }

    /// The same updates give the same Q-values in the dense and the sparse
    /// table, bit for bit, whatever the number of actions.
    #[test]
    fn dense_and_sparse_tables_agree() {
        for n_actions in [1, 6, 8, 9, 13] {
            let spec = spec(n_actions);
            let dense = SarsaParams::new().check().unwrap();
            let mut sparse = SarsaParams::new();
            sparse.dense_limit = 0;
            let sparse = sparse.check().unwrap();
            let mut agents = [Sarsa::new(&spec, dense).unwrap(), Sarsa::new(&spec, sparse).unwrap()];
            assert!(matches!(agents[0].table, Table::Dense { .. }));
            assert!(matches!(agents[1].table, Table::Sparse { .. }));
            for agent in &mut agents {
                let mut rng = rng_from_seed(5);
                let mut obs = vec![0.0, 0.0];
                let mut a = agent.begin_episode(&obs, &mut rng);
                for t in 0..2000u32 {
                    let next = vec![(t * 7 % 5) as f64, (t * 3 % 3) as f64];
                    let step = if t % 97 == 96 {
                        Step::terminated(1.0 + (a % 3) as f64)
                    } else {
                        Step::running(-0.01 * (a + 1) as f64)
                    };
                    a = agent.observe(&obs, a, step, &next, &mut rng);
                    obs = next;
                }
            }
            for x in 0..5 {
                for y in 0..3 {
                    let o = [x as f64, y as f64];
                    let (d, s) = (agents[0].q_values(&o), agents[1].q_values(&o));
                    assert_eq!(d.len(), n_actions);
                    assert_eq!(d, s, "cell ({x}, {y}) with {n_actions} actions");
                }
            }
            assert_eq!(agents[0].visited(), agents[1].visited());
        }
    }
}
