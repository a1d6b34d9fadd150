//! [`FrozenTable`]: flat SARSA's policy without its learner: the Q-values
//! of the visited cells of its table, and the mode it recommends.

use super::file::{self, FileKind, Header};
use super::{ActMode, Policy};
use crate::env::EnvSpec;
use crate::error::{Error, Result};
use crate::learn::Discretizer;
use crate::q::argmax;
use crate::rng::Rng;
use serde::{Deserialize, Serialize};

/// A frozen table policy: the greedy action of the observation's cell
/// ([`Sarsa::freeze`](crate::learn::Sarsa::freeze)); a cell the table never
/// visited has Q-values 0, as in the learner.
#[derive(Debug, Clone, PartialEq)]
pub struct FrozenTable {
    spec: EnvSpec,
    params: serde_json::Value,
    bins: usize,
    /// Visited cells, increasing.
    cells: Vec<u64>,
    /// Their Q-values, row after row.
    q: Vec<f64>,
    disc: Discretizer,
    zeros: Vec<f64>,
    /// The recommended way to act.
    mode: ActMode,
}

/// What a frozen table saves besides its header (spec, parameters).
#[derive(Serialize)]
struct BodyOut<'a> {
    bins: usize,
    cells: &'a [u64],
    q: &'a [f64],
    mode: ActMode,
}

/// The same, as it is read.
#[derive(Deserialize)]
struct Body {
    bins: usize,
    cells: Vec<u64>,
    q: Vec<f64>,
    /// Absent from files written before the modes: greedy.
    #[serde(default)]
    mode: ActMode,
}

impl FrozenTable {
    /// A frozen table over `spec` cut into `bins` bins per continuous
    /// feature, with the Q-values `q` (row after row) of the `cells`.
    /// Checks that the cells increase and lie in the table, that there is
    /// one row of finite values per cell. It recommends acting greedily
    /// ([`with_mode`](Self::with_mode) to change it).
    pub fn new(spec: EnvSpec, params: serde_json::Value, bins: usize, cells: Vec<u64>, q: Vec<f64>) -> Result<Self> {
        spec.validate()?;
        if !(1..=crate::learn::MAX_BINS).contains(&bins) {
            return Err(Error::Load(format!(
                "a frozen table with {bins} bins per feature; a table has between 1 and {} bins",
                crate::learn::MAX_BINS
            )));
        }
        let disc = Discretizer::new(&spec, bins)?;
        let bad = |m: String| Error::Load(format!("corrupt frozen table: {m}"));
        let a = spec.n_actions();
        if Some(q.len()) != cells.len().checked_mul(a) {
            return Err(bad(format!(
                "{} cells of {a} actions need {} Q-values, the file has {}",
                cells.len(),
                cells.len().saturating_mul(a),
                q.len()
            )));
        }
        if let Some(w) = cells.windows(2).position(|w| w[0] >= w[1]) {
            return Err(bad(format!(
                "cells {} and {} are not increasing",
                cells[w],
                cells[w + 1]
            )));
        }
        if let Some(&c) = cells.last().filter(|&&c| c >= disc.cells()) {
            return Err(bad(format!("cell {c} is past the table's {} cells", disc.cells())));
        }
        if let Some(i) = q.iter().position(|v| !v.is_finite()) {
            return Err(bad(format!("Q-value {i} is {}", q[i])));
        }
        Ok(FrozenTable {
            zeros: vec![0.0; a],
            spec,
            params,
            bins,
            cells,
            q,
            disc,
            mode: ActMode::Greedy,
        })
    }

    /// The features and actions the table acts on.
    pub fn spec(&self) -> &EnvSpec {
        &self.spec
    }
    /// Visited cells in the table.
    pub fn n_cells(&self) -> usize {
        self.cells.len()
    }
    /// The visited cells' indices, increasing ([`Discretizer`] cells).
    pub fn cells(&self) -> &[u64] {
        &self.cells
    }
    /// The visited cells' Q-values, cells x actions, row-major.
    pub fn q_values(&self) -> &[f64] {
        &self.q
    }
    /// The cell index of `obs` (whether visited or not; checked).
    pub fn cell(&self, obs: &[f64]) -> Result<u64> {
        self.spec.check_observation(obs)?;
        Ok(self.disc.index(obs))
    }
    /// Whether `obs` lands in a cell the learner visited (checked): an
    /// unvisited cell's values are all 0 and its greedy action is 0.
    pub fn visited(&self, obs: &[f64]) -> Result<bool> {
        Ok(self.cells.binary_search(&self.cell(obs)?).is_ok())
    }
    pub(crate) fn discretizer(&self) -> &Discretizer {
        &self.disc
    }
    /// Bins per continuous feature.
    pub fn bins(&self) -> usize {
        self.bins
    }
    /// The learner's parameters, as saved.
    pub fn params(&self) -> &serde_json::Value {
        &self.params
    }
    /// The recommended way to act ([`ActMode::Greedy`] unless set with
    /// [`with_mode`](Self::with_mode)).
    pub fn mode(&self) -> ActMode {
        self.mode
    }
    /// The same table recommending `mode` (checked; saved with the table).
    pub fn with_mode(mut self, mode: ActMode) -> Result<Self> {
        mode.validate()?;
        self.mode = mode;
        Ok(self)
    }
    /// The action for `obs` in the recommended [`mode`](Self::mode), the
    /// draws taken from `rng` ([`Policy::act_with`]).
    pub fn act_in_mode(&self, obs: &[f64], rng: &mut Rng) -> Result<usize> {
        self.act_with(obs, self.mode, rng)
    }

    fn row(&self, obs: &[f64]) -> &[f64] {
        let a = self.spec.n_actions();
        match self.cells.binary_search(&self.disc.index(obs)) {
            Ok(r) => &self.q[r * a..(r + 1) * a],
            Err(_) => &self.zeros,
        }
    }

    /// The header this table saves with.
    pub fn header(&self) -> Header {
        Header::new(FileKind::FrozenTable, "sarsa", self.params.clone(), &self.spec)
    }

    /// Save as a self-describing JSON file.
    pub fn to_json(&self) -> Result<String> {
        let body = BodyOut {
            bins: self.bins,
            cells: &self.cells,
            q: &self.q,
            mode: self.mode,
        };
        file::write(&self.header(), &body)
    }

    /// Load a file written by [`to_json`](Self::to_json), checking all of it.
    pub fn from_json(s: &str) -> Result<Self> {
        let (h, body) = file::split(s)?;
        Self::from_parts(h, body)
    }

    /// Build from a file's checked header and its body's text.
    pub(crate) fn from_parts(h: Header, body: &str) -> Result<Self> {
        let b: Body = file::read_body(&h, body, FileKind::FrozenTable)?;
        let bad = |e: Error| Error::Load(format!("corrupt frozen table: its recommended mode: {e}"));
        b.mode.validate().map_err(bad)?;
        FrozenTable::new(h.spec, h.params, b.bins, b.cells, b.q)?.with_mode(b.mode)
    }

    /// Load a file and check that it was made for `spec`.
    pub fn load_for(s: &str, spec: &EnvSpec) -> Result<Self> {
        let t = FrozenTable::from_json(s)?;
        file::check_fits(&t.spec, spec)?;
        Ok(t)
    }
}

impl Policy for FrozenTable {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }
    fn act(&self, obs: &[f64]) -> Result<usize> {
        self.spec.check_observation(obs)?;
        Ok(argmax(self.row(obs)))
    }
    fn action_values(&self, obs: &[f64]) -> Result<Option<&[f64]>> {
        self.spec.check_observation(obs)?;
        Ok(Some(self.row(obs)))
    }
    fn act_checked(&self, obs: &[f64]) -> Result<super::Decision> {
        let action = self.act(obs)?;
        let row = self.row(obs);
        let support = if !self.visited(obs)? {
            super::Support::NoVisits
        } else if row.iter().all(|&v| v == row[0]) {
            super::Support::Tie
        } else {
            super::Support::Learned { visits: None }
        };
        Ok(super::Decision { action, support })
    }
}
