//! `compare`: the benchmark against flat SARSA of
//! [`utree_lab::compare`], on envs a Python factory makes. The learners run
//! on the rayon pool with the GIL released; each env call takes the GIL for
//! its own duration.

use crate::convert::ObsShape;
use crate::pyenv::{take_error, ErrorSlot, PyEnv};
use crate::spec_from_json;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use utree::split::Method;
use utree::train::RunConfig;
use utree_lab::compare::{compare as lab_compare, Comparison, Settings};
use utree_lab::overrides;

/// Run every method on every seed, `episodes` episodes each, on envs of
/// `make_env(seed)`; play each final policy frozen for `eval_episodes`
/// episodes.
#[pyfunction]
#[pyo3(signature = (make_env, spec_json, shape, action_start, methods, seeds, episodes, sets_json, eval_episodes, eval_max_steps, progress_bar))]
#[allow(clippy::too_many_arguments)]
pub fn compare(
    py: Python<'_>,
    make_env: Py<PyAny>,
    spec_json: &str,
    shape: &str,
    action_start: i64,
    methods: Vec<String>,
    seeds: Vec<u64>,
    episodes: usize,
    sets_json: &str,
    eval_episodes: usize,
    eval_max_steps: u32,
    progress_bar: bool,
) -> PyResult<ComparisonResult> {
    let spec = spec_from_json(spec_json)?;
    let shape = ObsShape::parse(shape)?;
    let methods = methods
        .iter()
        .map(|m| {
            Method::parse(m).map_err(|_| {
                PyValueError::new_err(format!(
                    "invalid parameter `methods`: unknown method {m:?}; use sarsa, sands, smgr, ks, uks, igr, uigr or cqi"
                ))
            })
        })
        .collect::<PyResult<Vec<Method>>>()?;
    let sets: Vec<(String, serde_json::Value)> =
        serde_json::from_str(sets_json).map_err(|e| PyValueError::new_err(format!("config: {e}")))?;
    if episodes == 0 {
        return Err(PyValueError::new_err(
            "invalid parameter `episodes` = 0: learn at least one episode",
        ));
    }
    let mut settings = Settings::new(methods, seeds);
    settings.eval_episodes = eval_episodes;
    settings.eval_max_steps = eval_max_steps;
    settings.quiet = !progress_bar;
    settings.validate().map_err(PyValueError::new_err)?;
    let slot = ErrorSlot::default();
    let make = |seed: u64| -> Result<PyEnv, String> {
        Python::attach(|py| {
            let env = make_env.call1(py, (seed,))?;
            PyEnv::new(env.bind(py), spec.clone(), shape, action_start, slot.clone())
        })
        .map_err(|e| {
            let msg = e.to_string();
            let mut s = slot.lock().unwrap_or_else(|p| p.into_inner());
            s.get_or_insert(e);
            msg
        })
    };
    let config = |m: Method, seed: u64| overrides::apply(&RunConfig::new(m, episodes, seed), &sets);
    let out = py.detach(|| lab_compare(&settings, make, config));
    let cmp = match out {
        Ok(c) => c,
        Err(msg) => return Err(take_error(&slot).unwrap_or_else(|| PyValueError::new_err(msg))),
    };
    Ok(ComparisonResult { inner: cmp })
}

/// The figures of a comparison ([`Comparison`]).
#[pyclass(module = "utree._utree", frozen)]
pub struct ComparisonResult {
    inner: Comparison,
}

impl ComparisonResult {
    fn method(m: &str) -> PyResult<Method> {
        Method::parse(m).map_err(|_| PyValueError::new_err(format!("unknown method {m:?}")))
    }
}

#[pymethods]
impl ComparisonResult {
    /// The summary as JSON ([`Comparison::json`]).
    fn summary_json(&self) -> String {
        self.inner.json().to_string()
    }
    /// The markdown table ([`Comparison::table`]).
    fn table(&self) -> String {
        self.inner.table()
    }
    /// Every run's record as JSON (a list).
    fn runs_json(&self) -> PyResult<String> {
        serde_json::to_string(&self.inner.runs).map_err(|e| PyValueError::new_err(e.to_string()))
    }
    /// Mean and 95% CI half-width of `key` over `method`'s seeds.
    fn mean_ci(&self, method: &str, key: &str) -> PyResult<(f64, f64)> {
        let m = Self::method(method)?;
        if self.inner.by_seed(m, key).is_empty() {
            return Err(PyValueError::new_err(format!(
                "no figure `{key}` for `{method}`: use a key of summary()[\"methods\"][\"{method}\"] (greedy_return, success_rate, leaves, ...)"
            )));
        }
        Ok(self.inner.mean_ci(m, key))
    }
    /// `method` minus flat SARSA on `key`, paired by seed: `(mean, ci95,
    /// seeds ahead, seeds)`.
    fn paired(&self, method: &str, key: &str) -> PyResult<(f64, f64, usize, usize)> {
        self.mean_ci(method, key)?;
        let m = Self::method(method)?;
        let p = self.inner.paired_checked(m, key).map_err(PyValueError::new_err)?;
        Ok((p.mean, p.ci, p.ahead, p.n))
    }
}
