//! `Learner`: one learning agent of any method (a U-Tree, CQI or flat
//! SARSA) over a spec, trained on Gymnasium envs (`learn`), driven one step
//! at a time from outside (`begin` / `step` / `end`: the [`ControlLoop`]),
//! asked for actions (`predict`) and frozen into a policy.
//!
//! A run's streams are [`run_rngs`]`(seed)`, kept across calls: `learn(a)`
//! then `learn(b)` learns what `learn(a + b)` does, which is what the Rust
//! [`run`](utree::train::run) learns from the same configuration, when the
//! budget (`budget=`) is the same.

use crate::convert::{actions, observations, ObsShape, Rows};
use crate::pyenv::{take_error, ErrorSlot, PyEnv};
use crate::{spec_from_json, to_py};
use indicatif::{ProgressBar, ProgressStyle};
use pyo3::exceptions::{PyKeyboardInterrupt, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use utree::env::{EnvSpec, Status, Step};
use utree::rng::{run_rngs, Rng, SeedableRng};
use utree::split::Method;
use utree::train::{run_episode, Agent, Buffers, ControlLoop, EpisodeStats, RunConfig, Trained};
use utree_lab::overrides;

/// The method names `Learner` takes.
#[pyfunction]
pub fn methods() -> Vec<&'static str> {
    vec!["sarsa", "ks", "uks", "igr", "uigr", "smgr", "sands", "cqi"]
}

/// The agent, between episodes (`Free`, with the agent's random stream) or
/// inside the push-style loop. One per learner: its size does not matter.
#[allow(clippy::large_enum_variant)]
enum Slot {
    Free(Box<Trained>, Rng),
    Loop(Box<ControlLoop<Trained>>),
    Moving,
}

/// What a learner has once its budget is known.
struct State {
    cfg: RunConfig,
    slot: Slot,
    env_rng: Rng,
    buf: Buffers,
    episodes: usize,
}

impl State {
    fn trained(&self) -> &Trained {
        match &self.slot {
            Slot::Free(t, _) => t,
            Slot::Loop(l) => l.agent(),
            Slot::Moving => unreachable!("the slot is refilled before any call returns"),
        }
    }

    /// The agent out of the control loop (for `learn`); an error while an
    /// episode of the loop is running.
    fn free(&mut self) -> PyResult<(&mut Trained, &mut Rng)> {
        if let Slot::Loop(l) = &self.slot {
            if l.is_running() {
                return Err(PyRuntimeError::new_err(
                    "an episode of begin()/step() is running: close it with end() or abandon() first",
                ));
            }
        }
        if let Slot::Loop(_) = self.slot {
            let Slot::Loop(l) = std::mem::replace(&mut self.slot, Slot::Moving) else {
                unreachable!()
            };
            let (t, rng) = l.into_parts();
            self.slot = Slot::Free(Box::new(t), rng);
        }
        match &mut self.slot {
            Slot::Free(t, rng) => Ok((t, rng)),
            _ => unreachable!("freed above"),
        }
    }

    /// The control loop (for `begin` / `step` / `end`).
    fn control(&mut self, spec: &EnvSpec) -> PyResult<&mut ControlLoop<Trained>> {
        if let Slot::Free(..) = self.slot {
            let Slot::Free(t, rng) = std::mem::replace(&mut self.slot, Slot::Moving) else {
                unreachable!()
            };
            self.slot = Slot::Loop(Box::new(ControlLoop::with_rng(*t, spec, rng).map_err(to_py)?));
        }
        match &mut self.slot {
            Slot::Loop(l) => Ok(l),
            _ => unreachable!("moved into the loop above"),
        }
    }
}

/// A learner of one method over one spec (the Python `UTree` and `Sarsa`
/// wrap it).
#[pyclass(module = "utree._utree")]
pub struct Learner {
    spec: EnvSpec,
    method: Method,
    seed: u64,
    sets: Vec<(String, serde_json::Value)>,
    budget: Option<usize>,
    shape: ObsShape,
    action_start: i64,
    state: Option<State>,
}

impl Learner {
    /// The run's configuration for a budget of `episodes`, checked by
    /// building its learner.
    fn config(&self, episodes: usize) -> PyResult<RunConfig> {
        let cfg = overrides::apply(&RunConfig::new(self.method, episodes, self.seed), &self.sets)
            .map_err(|e| PyValueError::new_err(format!("config: {e}")))?;
        cfg.validate().map_err(to_py)?;
        Trained::new(&self.spec, &cfg).map_err(to_py)?;
        Ok(cfg)
    }

    /// The learner, built for `budget` (or the learner's own `budget=`) on
    /// first use.
    fn state(&mut self, first_budget: Option<usize>, env: Option<&PyEnv>) -> PyResult<&mut State> {
        if self.state.is_none() {
            let Some(budget) = self.budget.or(first_budget) else {
                return Err(PyRuntimeError::new_err(
                    "the learner has no episode budget yet: call learn() first, or pass budget= to the constructor \
                     (the exploration schedule is fitted to the budget)",
                ));
            };
            let mut cfg = self.config(budget)?;
            if let Some(env) = env {
                cfg = cfg.for_env(env);
            }
            let trained = Trained::new(&self.spec, &cfg).map_err(to_py)?;
            let (env_rng, agent_rng) = run_rngs(self.seed);
            self.state = Some(State {
                cfg,
                slot: Slot::Free(Box::new(trained), agent_rng),
                env_rng,
                buf: Buffers::default(),
                episodes: 0,
            });
        }
        Ok(self.state.as_mut().expect("built above"))
    }

    fn rows(&self, obs: &Bound<'_, PyAny>) -> PyResult<Rows> {
        let rows = observations(obs, self.spec.n_features(), self.shape)?;
        for row in rows.iter(self.spec.n_features()) {
            self.spec.check_observation(row).map_err(to_py)?;
        }
        Ok(rows)
    }

    fn one(&self, obs: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
        let rows = self.rows(obs)?;
        if rows.batch.is_some() {
            return Err(PyValueError::new_err(
                "begin/step/end take one observation, not a batch",
            ));
        }
        Ok(rows.data)
    }
}

/// A copy of `r` where it stands (the generator is not `Clone`): the same
/// seed, stream and position.
fn copy_rng(r: &Rng) -> Rng {
    let mut c = Rng::from_seed(r.get_seed());
    c.set_stream(r.get_stream());
    c.set_word_pos(r.get_word_pos());
    c
}

/// One episode's figures as a dict.
fn episode_dict<'py>(py: Python<'py>, index: usize, st: &EpisodeStats, leaves: usize) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("episode", index)?;
    d.set_item("length", st.length)?;
    d.set_item("return", st.ret)?;
    d.set_item("terminated", st.status == Status::Terminated)?;
    d.set_item("truncated", st.status == Status::Truncated)?;
    d.set_item("success", st.success)?;
    d.set_item("leaves", leaves)?;
    Ok(d)
}

/// How a `learn` call ended.
enum Outcome {
    Done,
    Stopped,
    EnvFailed(utree::Error),
    CallbackFailed(PyErr),
}

#[pymethods]
impl Learner {
    /// A learner of `method` over the spec `spec_json` (an `EnvSpec` as
    /// JSON), from `seed`, with the configuration overrides `sets_json`
    /// (a JSON list of `[dotted.path, value]`).
    #[new]
    #[pyo3(signature = (spec_json, method, seed, sets_json, budget, shape, action_start))]
    fn new(
        spec_json: &str,
        method: &str,
        seed: u64,
        sets_json: &str,
        budget: Option<usize>,
        shape: &str,
        action_start: i64,
    ) -> PyResult<Self> {
        let spec = spec_from_json(spec_json)?;
        let method = Method::parse(method).map_err(|_| {
            PyValueError::new_err(format!(
                "invalid parameter `method` = {method:?}: use one of {}",
                methods().join(", ")
            ))
        })?;
        let sets: Vec<(String, serde_json::Value)> =
            serde_json::from_str(sets_json).map_err(|e| PyValueError::new_err(format!("config: {e}")))?;
        if budget == Some(0) {
            return Err(PyValueError::new_err(
                "invalid parameter `budget` = 0: learn at least one episode",
            ));
        }
        let learner = Learner {
            spec,
            method,
            seed,
            sets,
            budget,
            shape: ObsShape::parse(shape)?,
            action_start,
            state: None,
        };
        // Every parameter is checked now, not at the first episode.
        learner.config(budget.unwrap_or(1))?;
        Ok(learner)
    }

    /// Learn `episodes` episodes on `env`. See the Python `UTree.learn`.
    #[pyo3(signature = (env, episodes, callback=None, progress_bar=false))]
    fn learn(
        &mut self,
        py: Python<'_>,
        env: &Bound<'_, PyAny>,
        episodes: usize,
        callback: Option<Py<PyAny>>,
        progress_bar: bool,
    ) -> PyResult<usize> {
        if episodes == 0 {
            return Err(PyValueError::new_err(
                "invalid parameter `episodes` = 0: learn at least one episode",
            ));
        }
        let slot = ErrorSlot::default();
        let mut penv = PyEnv::new(env, self.spec.clone(), self.shape, self.action_start, slot.clone())?;
        let state = self.state(Some(episodes), Some(&penv))?;
        state.free()?;
        let before = (
            state.trained().clone(),
            match &state.slot {
                Slot::Free(_, r) => copy_rng(r),
                _ => unreachable!("freed above"),
            },
            copy_rng(&state.env_rng),
            state.episodes,
        );
        let pb = if progress_bar {
            let pb = ProgressBar::new(episodes as u64);
            if let Ok(style) =
                ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {pos}/{len} episodes, {msg} (eta {eta})")
            {
                pb.set_style(style.progress_chars("=> "));
            }
            pb
        } else {
            ProgressBar::hidden()
        };
        let (done, outcome) = py.detach(|| {
            let State {
                slot,
                env_rng,
                buf,
                episodes: count,
                ..
            } = &mut *state;
            let Slot::Free(trained, agent_rng) = slot else {
                unreachable!("freed above")
            };
            for k in 0..episodes {
                let st = match run_episode(&mut penv, &mut **trained, env_rng, agent_rng, buf) {
                    Ok(st) => st,
                    Err(e) => return (k, Outcome::EnvFailed(e)),
                };
                *count += 1;
                pb.inc(1);
                if k % 64 == 0 {
                    pb.set_message(format!("{} leaves", trained.size()));
                }
                if let Some(cb) = &callback {
                    let stop = Python::attach(|py| -> PyResult<bool> {
                        let d = episode_dict(py, *count - 1, &st, trained.size())?;
                        let r = cb.call1(py, (d,))?;
                        let r = r.bind(py);
                        Ok(r.is_instance_of::<pyo3::types::PyBool>() && !r.is_truthy()?)
                    });
                    match stop {
                        Ok(true) => return (k + 1, Outcome::Stopped),
                        Ok(false) => {}
                        Err(e) => return (k + 1, Outcome::CallbackFailed(e)),
                    }
                }
            }
            (episodes, Outcome::Done)
        });
        pb.finish_and_clear();
        match outcome {
            Outcome::Done | Outcome::Stopped => Ok(done),
            Outcome::CallbackFailed(e) => Err(e),
            Outcome::EnvFailed(e) => {
                let err = take_error(&slot).unwrap_or_else(|| to_py(e));
                if err.is_instance_of::<PyKeyboardInterrupt>(py) {
                    // Ctrl-C keeps every episode that ended; the one it cut is abandoned.
                    return Err(err);
                }
                // Any other failure leaves the learner as it was before the call.
                let (trained, agent_rng, env_rng, count) = before;
                state.slot = Slot::Free(Box::new(trained), agent_rng);
                state.env_rng = env_rng;
                state.episodes = count;
                Err(err)
            }
        }
    }

    /// Greedy actions for one observation (an int) or a batch (an array).
    fn predict(&mut self, py: Python<'_>, obs: &Bound<'_, PyAny>) -> PyResult<Py<PyAny>> {
        let rows = self.rows(obs)?;
        let start = self.action_start;
        let n = self.spec.n_features();
        let state = self.state(None, None)?;
        let agent = state.trained();
        let acts: Vec<i64> = rows.iter(n).map(|r| start + agent.greedy_action(r) as i64).collect();
        actions(py, acts, rows.batch.is_some())
    }

    /// The frozen greedy policy as a file's JSON.
    fn freeze_json(&mut self) -> PyResult<String> {
        let state = self.state(None, None)?;
        state.trained().freeze().to_json().map_err(to_py)
    }

    /// The learner as a checkpoint (every sample and statistic; JSON).
    fn checkpoint_json(&mut self) -> PyResult<String> {
        let state = self.state(None, None)?;
        state.trained().to_json().map_err(to_py)
    }

    /// The run configuration as JSON (after the budget is known).
    fn config_json(&mut self) -> PyResult<String> {
        let state = self.state(None, None)?;
        serde_json::to_string(&state.cfg).map_err(|e| PyRuntimeError::new_err(e.to_string()))
    }

    /// Leaves (visited cells for a table), depth, splits per feature,
    /// episodes learned, exploration rate.
    fn stats<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let names: Vec<String> = self.spec.features.iter().map(|f| f.name.clone()).collect();
        let method = self.method.name();
        let state = self.state(None, None)?;
        let t = state.trained();
        let d = PyDict::new(py);
        d.set_item("method", method)?;
        d.set_item("episodes", state.episodes)?;
        d.set_item("epsilon", t.epsilon())?;
        match t.tree() {
            Some(tree) => {
                d.set_item("leaves", tree.n_leaves())?;
                d.set_item("depth", tree.max_depth())?;
                let splits = PyDict::new(py);
                for (name, c) in names.iter().zip(tree.split_counts()) {
                    splits.set_item(name, c)?;
                }
                d.set_item("splits", splits)?;
            }
            None => {
                d.set_item("leaves", t.size())?;
                d.set_item("depth", py.None())?;
                d.set_item("splits", PyDict::new(py))?;
            }
        }
        Ok(d)
    }

    /// The `top` most visited leaves as readable rules.
    #[pyo3(signature = (top=20))]
    fn rules(&mut self, top: Option<usize>) -> PyResult<String> {
        let state = self.state(None, None)?;
        match state.trained().tree() {
            Some(tree) => Ok(utree::tree::export::to_rules_top(tree, top)),
            None => Err(PyValueError::new_err(
                "flat SARSA learns a table, not a tree: it has no rules (stats() gives its visited cells)",
            )),
        }
    }

    /// Start an episode at `obs` (push style): the first action.
    fn begin(&mut self, obs: &Bound<'_, PyAny>) -> PyResult<i64> {
        let row = self.one(obs)?;
        let (spec, start) = (self.spec.clone(), self.action_start);
        let lp = self.state(None, None)?.control(&spec)?;
        Ok(start + lp.begin(&row).map_err(to_py)? as i64)
    }

    /// The last action earned `reward` and led to `obs`; the episode goes on.
    fn step(&mut self, reward: f64, obs: &Bound<'_, PyAny>) -> PyResult<i64> {
        let row = self.one(obs)?;
        let (spec, start) = (self.spec.clone(), self.action_start);
        let lp = self.state(None, None)?.control(&spec)?;
        Ok(start + lp.step(reward, &row).map_err(to_py)? as i64)
    }

    /// The last action ended the episode at `obs` with `reward`.
    #[pyo3(signature = (reward, obs, truncated=false, success=false))]
    fn end<'py>(
        &mut self,
        py: Python<'py>,
        reward: f64,
        obs: &Bound<'_, PyAny>,
        truncated: bool,
        success: bool,
    ) -> PyResult<Bound<'py, PyDict>> {
        if truncated && success {
            return Err(PyValueError::new_err(
                "an episode cut by a time limit (truncated=True) did not reach the goal: pass one of truncated, success",
            ));
        }
        let row = self.one(obs)?;
        let spec = self.spec.clone();
        let state = self.state(None, None)?;
        let step = match (truncated, success) {
            (true, _) => Step::truncated(reward),
            (false, true) => Step::success(reward),
            (false, false) => Step::terminated(reward),
        };
        let st = state.control(&spec)?.end(step, &row).map_err(to_py)?;
        state.episodes += 1;
        let leaves = state.trained().size();
        episode_dict(py, state.episodes - 1, &st, leaves)
    }

    /// Drop a running push-style episode (after the robot's loop failed).
    fn abandon(&mut self) {
        if let Some(State {
            slot: Slot::Loop(l), ..
        }) = &mut self.state
        {
            l.abandon();
        }
    }

    /// Episodes learned so far.
    #[getter]
    fn episodes(&self) -> usize {
        self.state.as_ref().map_or(0, |s| s.episodes)
    }

    /// The method's name.
    #[getter]
    fn method(&self) -> &'static str {
        self.method.name()
    }

    /// The spec as JSON.
    #[getter]
    fn spec_json(&self) -> PyResult<String> {
        serde_json::to_string(&self.spec).map_err(|e| PyRuntimeError::new_err(e.to_string()))
    }
}
