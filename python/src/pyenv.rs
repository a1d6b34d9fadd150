//! A Gymnasium environment as a utree [`Env`]: `reset(seed=...)` and
//! `step(action)` called on the Python object, their results converted and
//! checked by the learning loop like any Rust env's.
//!
//! A Python exception inside the env (or a Ctrl-C, seen at the next call)
//! cannot cross [`Env`]'s methods, which return no error: it is kept in the
//! env's error slot and the observation written is NaN, which the loop's
//! check refuses, ending the episode with an error. The caller then raises
//! the kept exception, with its traceback, instead of the check's message.

use crate::convert::{observations, ObsShape};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use std::sync::{Arc, Mutex};
use utree::env::{Env, EnvSpec, Step};
use utree::rng::{Rng, RngExt};

/// Where a Python env keeps the first exception it met.
pub type ErrorSlot = Arc<Mutex<Option<PyErr>>>;

/// The exception kept in `slot`, if any (taken: the slot is empty after).
pub fn take_error(slot: &ErrorSlot) -> Option<PyErr> {
    slot.lock().unwrap_or_else(|p| p.into_inner()).take()
}

/// A `gymnasium.Env` (any object with Gymnasium 1.x's `reset` and `step`).
pub struct PyEnv {
    env: Py<PyAny>,
    spec: EnvSpec,
    shape: ObsShape,
    action_start: i64,
    max_steps: Option<usize>,
    error: ErrorSlot,
}

impl PyEnv {
    /// Wrap `env`, whose observations are `spec`'s features shaped
    /// `shape` and whose action `i` is `action_start + i`; the episode
    /// limit is read from `env.spec.max_episode_steps` where it is set.
    pub fn new(
        env: &Bound<'_, PyAny>,
        spec: EnvSpec,
        shape: ObsShape,
        action_start: i64,
        error: ErrorSlot,
    ) -> PyResult<Self> {
        for m in ["reset", "step"] {
            if !env.hasattr(m)? {
                let ty = env.get_type().name()?.to_string();
                return Err(PyTypeError::new_err(format!(
                    "a `{ty}` has no `{m}` method: pass a gymnasium.Env (gymnasium.make(...))"
                )));
            }
        }
        let max_steps = env
            .getattr("spec")
            .ok()
            .filter(|s| !s.is_none())
            .and_then(|s| s.getattr("max_episode_steps").ok())
            .and_then(|m| m.extract::<usize>().ok())
            .filter(|&m| m > 0);
        Ok(PyEnv {
            env: env.clone().unbind(),
            spec,
            shape,
            action_start,
            max_steps,
            error,
        })
    }

    fn fail(&self, e: PyErr, obs: &mut Vec<f64>) {
        let mut slot = self.error.lock().unwrap_or_else(|p| p.into_inner());
        if slot.is_none() {
            *slot = Some(e);
        }
        obs.clear();
        obs.resize(self.spec.n_features().max(1), f64::NAN);
    }

    fn read_obs(&self, what: &str, value: &Bound<'_, PyAny>, obs: &mut Vec<f64>) -> PyResult<()> {
        let n = self.spec.n_features();
        let rows = observations(value, n, self.shape)
            .map_err(|e| PyValueError::new_err(format!("{what} returned a bad observation: {e}")))?;
        if rows.batch.is_some() {
            return Err(PyValueError::new_err(format!(
                "{what} returned a batch of observations; a single env returns one per step"
            )));
        }
        obs.clear();
        obs.extend_from_slice(&rows.data);
        Ok(())
    }

    fn try_reset(&self, py: Python<'_>, seed: u64, obs: &mut Vec<f64>) -> PyResult<()> {
        py.check_signals()?;
        let kwargs = PyDict::new(py);
        kwargs.set_item("seed", seed)?;
        let out = self.env.bind(py).call_method("reset", (), Some(&kwargs))?;
        let t = tuple_of(&out, 2, "env.reset()", "(observation, info)")?;
        self.read_obs("env.reset()", &t.get_item(0)?, obs)
    }

    fn try_step(&self, py: Python<'_>, action: usize, obs: &mut Vec<f64>) -> PyResult<Step> {
        py.check_signals()?;
        let a = self.action_start + action as i64;
        let out = self.env.bind(py).call_method1("step", (a,))?;
        let t = tuple_of(
            &out,
            5,
            "env.step()",
            "(observation, reward, terminated, truncated, info)",
        )?;
        self.read_obs("env.step()", &t.get_item(0)?, obs)?;
        let reward: f64 = t
            .get_item(1)?
            .extract()
            .map_err(|_| PyTypeError::new_err("env.step() returned a reward that is not a number"))?;
        let terminated = t.get_item(2)?.is_truthy()?;
        let truncated = t.get_item(3)?.is_truthy()?;
        let info = t.get_item(4)?;
        let success = match info.cast::<PyDict>() {
            Ok(d) => match d.get_item("is_success")? {
                Some(v) => v.is_truthy()?,
                None => false,
            },
            Err(_) => false,
        };
        Ok(match (terminated, truncated) {
            (true, _) if success => Step::success(reward),
            (true, _) => Step::terminated(reward),
            (false, true) => Step::truncated(reward),
            (false, false) => Step::running(reward),
        })
    }
}

fn tuple_of<'py>(out: &Bound<'py, PyAny>, len: usize, what: &str, want: &str) -> PyResult<Bound<'py, PyTuple>> {
    match out.cast::<PyTuple>() {
        Ok(t) if t.len() == len => Ok(t.clone()),
        _ => Err(PyTypeError::new_err(format!(
            "{what} must return {want}, as Gymnasium 1.x envs do; got {}",
            out.repr().map(|r| r.to_string()).unwrap_or_default()
        ))),
    }
}

impl Env for PyEnv {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    /// `env.reset(seed=s)`, `s` drawn from the run's env stream: a run
    /// replays bit for bit where the env is deterministic given its seed.
    fn reset(&mut self, rng: &mut Rng, obs: &mut Vec<f64>) {
        let seed = rng.random::<u64>() >> 1;
        Python::attach(|py| {
            if let Err(e) = self.try_reset(py, seed, obs) {
                self.fail(e, obs);
            }
        })
    }

    fn step(&mut self, action: usize, _rng: &mut Rng, obs: &mut Vec<f64>) -> Step {
        Python::attach(|py| match self.try_step(py, action, obs) {
            Ok(step) => step,
            Err(e) => {
                self.fail(e, obs);
                Step::terminated(0.0)
            }
        })
    }

    fn max_episode_steps(&self) -> Option<usize> {
        self.max_steps
    }
}
