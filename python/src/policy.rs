//! `FrozenPolicy`: a saved policy of either kind (a frozen tree or table,
//! or a checkpoint's learner frozen), loaded from a file's text, checked
//! against an environment's spec, asked for actions and values.

use crate::convert::{actions, observations, ObsShape, Rows};
use crate::{spec_from_json, to_py, SpecMismatchError};
use numpy::PyArrayMethods;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use utree::env::{EnvSpec, FeatureKind};
use utree::policy::{Frozen, Policy};

/// Bounds that agree to float32 precision are the same bounds: a `Box`'s
/// float32 bounds against a file's f64 ones.
fn close(a: f64, b: f64) -> bool {
    a == b || (a - b).abs() <= 1e-6 * a.abs().max(b.abs()).max(1.0)
}

/// The first difference between a file's spec and an env's that matters
/// to the policy: the number of features and actions, each feature's kind
/// and bounds, and its name where `names` says the env's names are the
/// user's own (`feature_names=`). `None` when they fit.
pub fn difference(saved: &EnvSpec, env: &EnvSpec, names: bool) -> Option<String> {
    if saved.n_features() != env.n_features() {
        return Some(format!(
            "the file's policy observes {} features but the environment has {}",
            saved.n_features(),
            env.n_features()
        ));
    }
    for (i, (s, e)) in saved.features.iter().zip(&env.features).enumerate() {
        if names && s.name != e.name {
            return Some(format!(
                "feature {i} is `{}` in the file but `{}` in the environment",
                s.name, e.name
            ));
        }
        let same = match (s.kind, e.kind) {
            (FeatureKind::Discrete { min: a, max: b }, FeatureKind::Discrete { min: c, max: d }) => a == c && b == d,
            (FeatureKind::Continuous { low: a, high: b }, FeatureKind::Continuous { low: c, high: d }) => {
                close(a, c) && close(b, d)
            }
            _ => false,
        };
        if !same {
            return Some(format!(
                "feature {i} `{}` is {} in the file but {} in the environment{}",
                s.name,
                kind_text(&s.kind),
                kind_text(&e.kind),
                match e.kind {
                    FeatureKind::Continuous { .. } =>
                        "; pass the file's bounds with bounds=, or convert the observation with observation=",
                    FeatureKind::Discrete { .. } => "; convert the observation with observation=",
                }
            ));
        }
    }
    if saved.n_actions() != env.n_actions() {
        return Some(format!(
            "the file's policy has {} actions but the environment has {}",
            saved.n_actions(),
            env.n_actions()
        ));
    }
    None
}

fn kind_text(k: &FeatureKind) -> String {
    match *k {
        FeatureKind::Discrete { min, max } => format!("discrete {min}..={max}"),
        FeatureKind::Continuous { low, high } => format!("continuous [{low}, {high}]"),
    }
}

/// A frozen policy, with how its observations arrive and its first action.
#[pyclass(module = "utree._utree")]
pub struct FrozenPolicy {
    frozen: Frozen,
    shape: ObsShape,
    action_start: i64,
}

impl FrozenPolicy {
    fn rows(&self, obs: &Bound<'_, PyAny>) -> PyResult<Rows> {
        observations(obs, self.frozen.spec().n_features(), self.shape)
    }
}

#[pymethods]
impl FrozenPolicy {
    /// The policy of a utree file's text. With `env_spec_json` (the env's
    /// spec as JSON), the file must fit it ([`difference`]; names compared
    /// when `check_names`), else a `SpecMismatchError`; with `n_actions`
    /// alone, only the number of actions is checked.
    #[staticmethod]
    #[pyo3(signature = (text, shape, action_start=0, env_spec_json=None, check_names=false, n_actions=None))]
    fn from_json(
        text: &str,
        shape: &str,
        action_start: i64,
        env_spec_json: Option<&str>,
        check_names: bool,
        n_actions: Option<usize>,
    ) -> PyResult<Self> {
        let frozen = Frozen::from_any_json(text).map_err(to_py)?;
        if let Some(env) = env_spec_json {
            let env = spec_from_json(env)?;
            if let Some(d) = difference(frozen.spec(), &env, check_names) {
                return Err(SpecMismatchError::new_err(format!(
                    "the file does not fit this environment: {d}"
                )));
            }
        }
        if let Some(n) = n_actions.filter(|&n| n != frozen.spec().n_actions()) {
            return Err(SpecMismatchError::new_err(format!(
                "the file does not fit this environment: the file's policy has {} actions but the environment has {n}",
                frozen.spec().n_actions()
            )));
        }
        Ok(FrozenPolicy {
            frozen,
            shape: ObsShape::parse(shape)?,
            action_start,
        })
    }

    /// The file's text (the kind's own format).
    fn to_json(&self) -> PyResult<String> {
        self.frozen.to_json().map_err(to_py)
    }

    /// Greedy actions for one observation (an int) or a batch (an array).
    fn predict(&self, py: Python<'_>, obs: &Bound<'_, PyAny>) -> PyResult<Py<PyAny>> {
        let rows = self.rows(obs)?;
        let n = self.frozen.spec().n_features();
        let acts = rows
            .iter(n)
            .map(|r| self.frozen.act(r).map(|a| self.action_start + a as i64))
            .collect::<utree::Result<Vec<i64>>>()
            .map_err(to_py)?;
        actions(py, acts, rows.batch.is_some())
    }

    /// The action values behind `predict`: shape `(n_actions,)`, or
    /// `(k, n_actions)` for a batch.
    fn action_values(&self, py: Python<'_>, obs: &Bound<'_, PyAny>) -> PyResult<Py<PyAny>> {
        let rows = self.rows(obs)?;
        let (n, a) = (self.frozen.spec().n_features(), self.frozen.spec().n_actions());
        let mut q = Vec::with_capacity(rows.data.len() / n.max(1) * a);
        for r in rows.iter(n) {
            let v = self
                .frozen
                .action_values(r)
                .map_err(to_py)?
                .ok_or_else(|| PyRuntimeError::new_err("this policy has no action values"))?;
            q.extend_from_slice(v);
        }
        let arr = numpy::PyArray1::from_vec(py, q);
        Ok(match rows.batch {
            Some(k) => arr.reshape([k, a])?.into_any().unbind(),
            None => arr.into_any().unbind(),
        })
    }

    /// The `top` most visited leaves as readable rules (a tree policy).
    #[pyo3(signature = (top=20))]
    fn rules(&self, top: Option<usize>) -> PyResult<String> {
        match &self.frozen {
            Frozen::Tree(t) => Ok(utree::tree::export::to_rules_top(t, top)),
            Frozen::Table(_) => Err(PyValueError::new_err(
                "a flat SARSA table has no rules; only tree policies do",
            )),
        }
    }

    /// `"tree"` or `"table"`.
    #[getter]
    fn kind(&self) -> &'static str {
        match self.frozen {
            Frozen::Tree(_) => "tree",
            Frozen::Table(_) => "table",
        }
    }

    /// Leaves of a tree, cells of a table.
    #[getter]
    fn size(&self) -> usize {
        match &self.frozen {
            Frozen::Tree(t) => t.n_leaves(),
            Frozen::Table(t) => t.n_cells(),
        }
    }

    /// The file's spec as JSON.
    #[getter]
    fn spec_json(&self) -> PyResult<String> {
        serde_json::to_string(self.frozen.spec()).map_err(|e| PyRuntimeError::new_err(e.to_string()))
    }
}
