//! CartPole-v1 (Barto, Sutton and Anderson 1983, as in Gymnasium): push a
//! cart left or right to keep a pole upright.
//!
//! Units: metres, radians, seconds; the pole angle is 0 upright and
//! positive clockwise, as in Gymnasium.

use utree::env::{Env, EnvSpec, Feature, Step};
use utree::rng::{Rng, RngExt};

const GRAVITY: f64 = 9.8;
const MASS_CART: f64 = 1.0;
const MASS_POLE: f64 = 0.1;
const TOTAL_MASS: f64 = MASS_CART + MASS_POLE;
/// Half the pole's length, m.
const LENGTH: f64 = 0.5;
const POLE_MASS_LENGTH: f64 = MASS_POLE * LENGTH;
/// Push, N.
const FORCE: f64 = 10.0;
/// Integration step (explicit Euler), s.
const TAU: f64 = 0.02;
/// The episode ends when the pole leans past 12 degrees.
pub const THETA_LIMIT: f64 = 12.0 * 2.0 * std::f64::consts::PI / 360.0;
/// ... or the cart leaves [-2.4, 2.4] m.
pub const X_LIMIT: f64 = 2.4;
/// Steps before the episode is cut (v1).
pub const MAX_STEPS: u32 = 500;

/// CartPole-v1. Observation: cart position (m), cart velocity (m/s), pole
/// angle (rad), pole angular velocity (rad/s). Actions: push left, push
/// right. Reward +1 every step, the last one included; the episode
/// terminates when the pole leans past 12 degrees or the cart leaves
/// [-2.4, 2.4] m, and is truncated after 500 steps. Starts: every state
/// variable uniform in [-0.05, 0.05].
#[derive(Debug, Clone)]
pub struct CartPole {
    spec: EnvSpec,
    s: [f64; 4],
    t: u32,
}

impl Default for CartPole {
    fn default() -> Self {
        Self::new()
    }
}

impl CartPole {
    /// The task.
    pub fn new() -> Self {
        CartPole {
            spec: EnvSpec {
                name: "cartpole".into(),
                features: vec![
                    Feature::continuous("x", -2.4, 2.4).with_unit("m"),
                    // Gymnasium leaves the velocities unbounded; these
                    // nominal bounds only place the flat table's bins.
                    Feature::continuous("x_dot", -3.0, 3.0).with_unit("m/s"),
                    Feature::continuous("theta", -THETA_LIMIT, THETA_LIMIT).with_unit("rad"),
                    Feature::continuous("theta_dot", -3.5, 3.5).with_unit("rad/s"),
                ],
                actions: vec!["push_left".into(), "push_right".into()],
            },
            s: [0.0; 4],
            t: 0,
        }
    }

    /// The state `[x, x_dot, theta, theta_dot]`.
    pub fn state(&self) -> [f64; 4] {
        self.s
    }

    /// Set the state (for tests and replays); the episode's step count
    /// starts over.
    pub fn set_state(&mut self, s: [f64; 4]) {
        self.s = s;
        self.t = 0;
    }

    /// Write the observation of the current state (what `reset` and
    /// `step` write): the state itself.
    pub fn observe(&self, obs: &mut Vec<f64>) {
        obs.extend_from_slice(&self.s);
    }
}

impl Env for CartPole {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    fn reset(&mut self, rng: &mut Rng, obs: &mut Vec<f64>) {
        for v in &mut self.s {
            *v = rng.random_range(-0.05..0.05);
        }
        self.t = 0;
        self.observe(obs);
    }

    fn step(&mut self, action: usize, _rng: &mut Rng, obs: &mut Vec<f64>) -> Step {
        let [x, x_dot, theta, theta_dot] = self.s;
        let force = if action == 1 { FORCE } else { -FORCE };
        let (sin, cos) = theta.sin_cos();
        let temp = (force + POLE_MASS_LENGTH * theta_dot * theta_dot * sin) / TOTAL_MASS;
        let theta_acc = (GRAVITY * sin - cos * temp) / (LENGTH * (4.0 / 3.0 - MASS_POLE * cos * cos / TOTAL_MASS));
        let x_acc = temp - POLE_MASS_LENGTH * theta_acc * cos / TOTAL_MASS;
        self.s = [
            x + TAU * x_dot,
            x_dot + TAU * x_acc,
            theta + TAU * theta_dot,
            theta_dot + TAU * theta_acc,
        ];
        self.t += 1;
        self.observe(obs);
        let [x, _, theta, _] = self.s;
        if !(-X_LIMIT..=X_LIMIT).contains(&x) || !(-THETA_LIMIT..=THETA_LIMIT).contains(&theta) {
            Step::terminated(1.0)
        } else if self.t >= MAX_STEPS {
            Step::truncated(1.0)
        } else {
            Step::running(1.0)
        }
    }
    fn max_episode_steps(&self) -> Option<usize> {
        Some(MAX_STEPS as usize)
    }
}
