//! Observation -> table cell: the flat table's partition of the observation
//! space, also the starting grid of a tree ([`Extensions::initial_bins`](super::Extensions::initial_bins)).
//!
//! Discrete features index the table by value; continuous features are cut
//! into `bins` uniform bins over their declared bounds (values outside are
//! clamped to the end bins).

use crate::env::{EnvSpec, FeatureKind};
use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};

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

    /// Feature `f`'s axis as exported code computes it: `(discrete, low,
    /// width, n)`: a discrete axis's `low` is its smallest value (width 1),
    /// a continuous one's its lower bound and bin width; `n` cells.
    pub(crate) fn axis(&self, f: usize) -> (bool, f64, f64, u64) {
        match self.axes[f] {
            Axis::Discrete { min, n } => (true, min as f64, 1.0, n),
            Axis::Continuous { low, width, n } => (false, low, width, n),
        }
    }

    /// Place value of each feature's cell in the index.
    pub(crate) fn strides(&self) -> &[u64] {
        &self.strides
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
