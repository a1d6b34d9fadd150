//! The flat baseline: tabular SARSA over a discretised observation, with the
//! paper's decaying epsilon-greedy schedule.
//!
//! Discrete features index the table by value; continuous features are cut
//! into `bins` uniform bins over their declared bounds (values outside are
//! clamped to the end bins). The table is dense when it has at most
//! `dense_limit` cells and a hash map over visited cells otherwise.

use crate::config::{check_td, Checked};
use crate::env::{EnvSpec, FeatureKind, Status, Step};
use crate::error::{Error, Result};
use crate::policy::{EpsilonSchedule, Explorer};
use crate::rng::Rng;
use crate::segment::{td_target, Segment};
use crate::trace::{check_lambda, Traces};
use crate::train::Agent;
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
    /// Discount, in `[0, 1)`.
    pub gamma: f64,
    /// Exploration schedule.
    pub epsilon: EpsilonSchedule,
    /// Bins per continuous feature (at least 1).
    pub bins: usize,
    /// Largest table, in cells, that is stored densely.
    pub dense_limit: u64,
    /// Trace decay of SARSA(lambda), in `[0, 1]`; 0 (the default) is the
    /// paper's one-step SARSA. **Not in the paper**: see [`crate::trace`].
    #[serde(default)]
    pub lambda: f64,
    /// Q-value of every cell before its first update (**default** 0, the
    /// paper's; see [`crate::learner::UTreeParams::q_init`]). **Not in the
    /// paper.**
    #[serde(default)]
    pub q_init: f64,
    /// SMDP updates on the cells (**default** off, the paper's one-step
    /// updates; see [`crate::segment`]). **Not in the paper.**
    #[serde(default)]
    pub smdp: bool,
}

impl Default for SarsaParams {
    fn default() -> Self {
        SarsaParams {
            alpha: 0.1,
            gamma: 0.95,
            epsilon: EpsilonSchedule::default(),
            bins: 10,
            dense_limit: 4_000_000,
            lambda: 0.0,
            q_init: 0.0,
            smdp: false,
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
    /// Turn SMDP updates on the cells on or off (off = the paper's).
    pub fn smdp(mut self, on: bool) -> Self {
        self.smdp = on;
        self
    }
    /// Validate.
    pub fn check(self) -> Result<Checked<Self>> {
        check_td(self.alpha, self.gamma)?;
        check_lambda(self.lambda)?;
        self.epsilon.validate()?;
        if self.bins == 0 {
            return Err(Error::param(
                "bins",
                self.bins,
                "use at least one bin per continuous feature",
            ));
        }
        if !self.q_init.is_finite() {
            return Err(Error::param(
                "q_init",
                self.q_init,
                "the initial Q-value must be a finite number",
            ));
        }
        Ok(Checked(self))
    }
}

/// Maps an observation to a table cell (mixed-radix index).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Discretizer {
    axes: Vec<Axis>,
    /// Place value of each axis in the mixed-radix index (the product of the
    /// later axes' sizes): the index is a sum of independent products
    /// rather than a chain of multiply-adds.
    strides: Vec<u64>,
    cells: u64,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
enum Axis {
    Discrete { min: i64, n: u64 },
    Continuous { low: f64, width: f64, n: u64 },
}

impl Discretizer {
    /// Build from a spec with `bins` bins per continuous feature.
    pub fn new(spec: &EnvSpec, bins: usize) -> Result<Self> {
        spec.validate()?;
        let mut cells: u64 = 1;
        let mut axes = Vec::with_capacity(spec.n_features());
        for f in &spec.features {
            let axis = match f.kind {
                FeatureKind::Discrete { min, max } => Axis::Discrete {
                    min,
                    n: (max - min + 1) as u64,
                },
                FeatureKind::Continuous { low, high } => Axis::Continuous {
                    low,
                    width: (high - low) / bins as f64,
                    n: bins as u64,
                },
            };
            let n = match axis {
                Axis::Discrete { n, .. } | Axis::Continuous { n, .. } => n,
            };
            cells = cells.checked_mul(n).ok_or_else(|| {
                Error::InvalidSpec("the flat table would have more than 2^64 cells; use fewer bins or features".into())
            })?;
            axes.push(axis);
        }
        let mut strides = vec![1u64; axes.len()];
        for i in (0..axes.len().saturating_sub(1)).rev() {
            let n = match axes[i + 1] {
                Axis::Discrete { n, .. } | Axis::Continuous { n, .. } => n,
            };
            strides[i] = strides[i + 1] * n;
        }
        Ok(Discretizer { axes, strides, cells })
    }

    /// Number of cells (the flat table's state count).
    pub fn cells(&self) -> u64 {
        self.cells
    }

    /// Cells along each feature (index = feature): `bins` for a continuous
    /// feature, one per value for a discrete one.
    pub fn shape(&self) -> impl Iterator<Item = u64> + '_ {
        self.axes.iter().map(|a| match *a {
            Axis::Discrete { n, .. } | Axis::Continuous { n, .. } => n,
        })
    }

    /// The thresholds between the cells along feature `f`, in increasing
    /// order (`shape` minus one of them): `low + i * width` inside a
    /// continuous feature's bounds, `v + 0.5` between a discrete feature's
    /// values. Splitting at each (`x <= t` to the left) gives this table's
    /// cells, but for values exactly on a threshold, which [`Self::index`]
    /// puts in the upper cell.
    pub fn cuts(&self, f: usize) -> Vec<f64> {
        match self.axes[f] {
            Axis::Discrete { min, n } => (1..n).map(|i| (min + i as i64) as f64 - 0.5).collect(),
            Axis::Continuous { low, width, n } => (1..n).map(|i| low + i as f64 * width).collect(),
        }
    }

    /// Cell index of `obs`.
    #[inline]
    pub fn index(&self, obs: &[f64]) -> u64 {
        let mut idx = 0u64;
        for ((axis, &stride), &v) in self.axes.iter().zip(&self.strides).zip(obs) {
            let i = match *axis {
                Axis::Discrete { min, n } => ((v as i64) - min).clamp(0, n as i64 - 1) as u64,
                Axis::Continuous { low, width, n } => {
                    // Truncation is the floor for x > 0 (and `floor` is a libm call).
                    let x = (v - low) / width;
                    if x > 0.0 {
                        (x as u64).min(n - 1)
                    } else {
                        0
                    }
                }
            };
            idx += i * stride;
        }
        idx
    }
}

#[derive(Debug, Clone, Serialize, Deserialize)]
enum Table {
    Dense {
        q: Vec<f64>,
        /// One bit per cell (a bit set stays in cache where a `Vec<bool>` would not).
        visited: Vec<u64>,
        n_visited: usize,
    },
    Sparse {
        rows: HashMap<u64, u32>,
        q: Vec<f64>,
    },
}

/// Tabular SARSA (the paper's flat baseline).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Sarsa {
    params: Checked<SarsaParams>,
    disc: Discretizer,
    n_actions: usize,
    table: Table,
    eps: f64,
    row: usize,
    #[serde(skip)]
    traces: Traces,
    #[serde(skip)]
    explorer: Explorer,
    /// The current run of steps in one cell with one action (`smdp`).
    #[serde(skip)]
    segment: Segment,
}

impl Sarsa {
    /// A new table for `spec`, all Q-values 0.
    pub fn new(spec: &EnvSpec, params: Checked<SarsaParams>) -> Result<Self> {
        let disc = Discretizer::new(spec, params.bins)?;
        let n_actions = spec.n_actions();
        let table = if disc.cells() <= params.dense_limit {
            Table::Dense {
                q: crate::pages::filled_vec(disc.cells() as usize * n_actions, params.q_init),
                visited: vec![0; (disc.cells() as usize).div_ceil(64)],
                n_visited: 0,
            }
        } else {
            Table::Sparse {
                rows: HashMap::new(),
                q: Vec::new(),
            }
        };
        Ok(Sarsa {
            eps: params.epsilon.start,
            params,
            disc,
            n_actions,
            table,
            row: 0,
            traces: Traces::default(),
            explorer: Explorer::default(),
            segment: Segment::default(),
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
            Table::Dense { q, .. } => q[cell as usize * a..(cell as usize + 1) * a].to_vec(),
            Table::Sparse { rows, q } => match rows.get(&cell) {
                Some(&r) => q[r as usize * a..(r as usize + 1) * a].to_vec(),
                None => vec![self.params.q_init; a],
            },
        }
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
                    q.extend(std::iter::repeat_n(self.params.q_init, self.n_actions));
                }
                r as usize
            }
        }
    }

    #[inline]
    fn q_mut(&mut self, row: usize, action: usize) -> &mut f64 {
        &mut self.table.q_mut()[row * self.n_actions + action]
    }
}

impl Table {
    /// The Q-values of `row` (a method of the table alone, so that it can be
    /// borrowed beside the agent's other fields).
    #[inline]
    fn row(&self, row: usize, n_actions: usize) -> &[f64] {
        match self {
            Table::Dense { q, .. } | Table::Sparse { q, .. } => &q[row * n_actions..(row + 1) * n_actions],
        }
    }

    /// All Q-values, row-major.
    #[inline]
    fn q_mut(&mut self) -> &mut [f64] {
        match self {
            Table::Dense { q, .. } | Table::Sparse { q, .. } => q,
        }
    }
}

impl Agent for Sarsa {
    fn begin_episode(&mut self, obs: &[f64], rng: &mut Rng) -> usize {
        self.traces.clear();
        self.segment = Segment::default();
        self.row = self.row_of(obs);
        self.explorer.reset();
        let q = self.table.row(self.row, self.n_actions);
        self.explorer.act(q, self.eps, &self.params.epsilon, rng)
    }

    fn observe(&mut self, _obs: &[f64], action: usize, step: Step, next_obs: &[f64], rng: &mut Rng) -> usize {
        let terminal = step.status == Status::Terminated;
        let (next_q, next_row, next_action) = if terminal {
            (0.0, self.row, 0)
        } else {
            let nr = self.row_of(next_obs);
            let q = self.table.row(nr, self.n_actions);
            let na = self.explorer.act(q, self.eps, &self.params.epsilon, rng);
            (q[na], nr, na)
        };
        let goes_on = step.status == Status::Running && next_row == self.row && next_action == action;
        let segment = self.params.smdp.then_some(&mut self.segment);
        let Some((target, discount)) = td_target(segment, step.reward, self.params.gamma, next_q, goes_on) else {
            return next_action;
        };
        let alpha = self.params.alpha;
        if self.params.lambda > 0.0 {
            let delta = target - *self.q_mut(self.row, action);
            self.traces.visit(self.row as u32, action);
            let decay = discount * self.params.lambda;
            let (q, a) = (self.table.q_mut(), self.n_actions);
            self.traces
                .apply(alpha * delta, decay, |r, b, d| q[r as usize * a + b] += d);
        } else {
            let q = self.q_mut(self.row, action);
            *q += alpha * (target - *q);
        }
        self.row = next_row;
        next_action
    }

    fn end_episode(&mut self, _rng: &mut Rng) -> Result<()> {
        self.eps = self.params.epsilon.next(self.eps);
        Ok(())
    }

    fn greedy_action(&self, obs: &[f64]) -> usize {
        let q = self.q_values(obs);
        crate::policy::argmax(&q)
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
            if let Some(row) = q.get(cell * a..(cell + 1) * a) {
                crate::prefetch::prefetch(row.as_ptr());
                crate::prefetch::prefetch(row.as_ptr().wrapping_add(a - 1));
            }
            if let Some(w) = visited.get(cell / 64) {
                crate::prefetch::prefetch(w);
            }
        }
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
