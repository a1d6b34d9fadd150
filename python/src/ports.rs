//! `Port`: utree's Rust ports of the classic tasks, driven from Python, so
//! that a test can step them beside Gymnasium's own envs from the same
//! state with the same actions (`tests/test_ports.py`), and a policy can be
//! scored on the port it was learned on.

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use utree::env::{Env, Status};
use utree::rng::{rng_from_seed, Rng};
use utree_envs::classic::{Acrobot, CartPole, CliffWalking, FrozenLake, MountainCar};

enum Task {
    CartPole(CartPole),
    MountainCar(MountainCar),
    Acrobot(Acrobot),
    CliffWalking(CliffWalking),
    FrozenLake(FrozenLake),
}

/// One of the ports: `cartpole`, `mountaincar`, `acrobot`, `cliffwalking`
/// or `frozenlake` (8 x 8; `slippery=False` for the deterministic lake).
#[pyclass(module = "utree._utree")]
pub struct Port {
    task: Task,
    rng: Rng,
}

impl Port {
    fn env(&mut self) -> &mut dyn Env {
        match &mut self.task {
            Task::CartPole(e) => e,
            Task::MountainCar(e) => e,
            Task::Acrobot(e) => e,
            Task::CliffWalking(e) => e,
            Task::FrozenLake(e) => e,
        }
    }
}

fn values<const N: usize>(v: &[f64], what: &str) -> PyResult<[f64; N]> {
    v.try_into()
        .map_err(|_| PyValueError::new_err(format!("{what} takes {N} values, got {}", v.len())))
}

#[pymethods]
impl Port {
    #[new]
    #[pyo3(signature = (name, slippery=true, seed=0))]
    fn new(name: &str, slippery: bool, seed: u64) -> PyResult<Self> {
        let task = match name {
            "cartpole" => Task::CartPole(CartPole::new()),
            "mountaincar" => Task::MountainCar(MountainCar::new()),
            "acrobot" => Task::Acrobot(Acrobot::new()),
            "cliffwalking" => Task::CliffWalking(CliffWalking::new()),
            "frozenlake" => Task::FrozenLake(FrozenLake::with_slippery(slippery)),
            other => {
                return Err(PyValueError::new_err(format!(
                    "unknown port `{other}`: use cartpole, mountaincar, acrobot, cliffwalking or frozenlake"
                )))
            }
        };
        Ok(Port {
            task,
            rng: rng_from_seed(seed),
        })
    }

    /// Start an episode (the port's own start distribution, from its stream).
    fn reset(&mut self) -> Vec<f64> {
        let mut rng = std::mem::replace(&mut self.rng, rng_from_seed(0));
        let mut obs = Vec::new();
        self.env().reset(&mut rng, &mut obs);
        self.rng = rng;
        obs
    }

    /// Put the task in a state: CartPole `[x, x_dot, theta, theta_dot]`,
    /// MountainCar `[position, velocity]`, Acrobot `[theta1, theta2,
    /// dtheta1, dtheta2]`, the grids `[row, col]`. The episode's step
    /// count starts over.
    fn set_state(&mut self, state: Vec<f64>) -> PyResult<()> {
        match &mut self.task {
            Task::CartPole(e) => e.set_state(values::<4>(&state, "set_state")?),
            Task::Acrobot(e) => e.set_state(values::<4>(&state, "set_state")?),
            Task::MountainCar(e) => {
                let [p, v] = values::<2>(&state, "set_state")?;
                e.set_state(p, v)
            }
            Task::CliffWalking(e) => {
                let [r, c] = values::<2>(&state, "set_state")?;
                e.set_position(r as i64, c as i64)
            }
            Task::FrozenLake(e) => {
                let [r, c] = values::<2>(&state, "set_state")?;
                e.set_position(r as i64, c as i64)
            }
        }
        Ok(())
    }

    /// The observation of the current state.
    fn observation(&self) -> Vec<f64> {
        let mut obs = Vec::new();
        match &self.task {
            Task::CartPole(e) => e.observe(&mut obs),
            Task::MountainCar(e) => e.observe(&mut obs),
            Task::Acrobot(e) => e.observe(&mut obs),
            Task::CliffWalking(e) => e.observe(&mut obs),
            Task::FrozenLake(e) => e.observe(&mut obs),
        }
        obs
    }

    /// The state `set_state` takes.
    fn state(&self) -> Vec<f64> {
        match &self.task {
            Task::CartPole(e) => e.state().to_vec(),
            Task::Acrobot(e) => e.state().to_vec(),
            Task::MountainCar(e) => {
                let (p, v) = e.state();
                vec![p, v]
            }
            Task::CliffWalking(e) => {
                let (r, c) = e.position();
                vec![r as f64, c as f64]
            }
            Task::FrozenLake(_) => self.observation(),
        }
    }

    /// One step: `(observation, reward, terminated, truncated, success)`.
    fn step(&mut self, action: usize) -> PyResult<(Vec<f64>, f64, bool, bool, bool)> {
        let n = self.env().spec().n_actions();
        if action >= n {
            return Err(PyValueError::new_err(format!(
                "action {action}: the port has {n} actions"
            )));
        }
        let mut rng = std::mem::replace(&mut self.rng, rng_from_seed(0));
        let mut obs = Vec::new();
        let step = self.env().step(action, &mut rng, &mut obs);
        self.rng = rng;
        Ok((
            obs,
            step.reward,
            step.status == Status::Terminated,
            step.status == Status::Truncated,
            step.success,
        ))
    }

    /// The port's spec as JSON.
    #[getter]
    fn spec_json(&mut self) -> PyResult<String> {
        serde_json::to_string(self.env().spec()).map_err(|e| PyValueError::new_err(e.to_string()))
    }
}
