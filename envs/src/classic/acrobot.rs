//! Acrobot-v1 (Sutton 1996, the book's dynamics, as in Gymnasium): a
//! two-link pendulum actuated at the joint between the links must swing its
//! tip above a line one link's length over the pivot.
//!
//! Units: radians and radians per second; link lengths and masses 1.

use std::f64::consts::PI;
use utree::env::{Env, EnvSpec, Feature, Step};
use utree::rng::{Rng, RngExt};

const DT: f64 = 0.2;
const LINK_MASS: f64 = 1.0;
const LINK_LENGTH_1: f64 = 1.0;
/// Position of each link's centre of mass.
const LINK_COM: f64 = 0.5;
const LINK_MOI: f64 = 1.0;
const MAX_VEL_1: f64 = 4.0 * PI;
const MAX_VEL_2: f64 = 9.0 * PI;
const G: f64 = 9.8;
/// Steps before the episode is cut.
pub const MAX_STEPS: u32 = 500;

/// Acrobot-v1. Observation: cos and sin of both joint angles, and both
/// angular velocities (bounded at 4 pi and 9 pi rad/s). Actions: torque -1,
/// 0, +1 on the joint between the links. Reward -1 every step and 0 on the
/// step that reaches the goal (`-cos(t1) - cos(t1 + t2) > 1`), which ends
/// the episode (a success); truncated after 500 steps. Starts: both angles
/// and both velocities uniform in [-0.1, 0.1]. One step integrates the
/// dynamics over 0.2 s with one classical Runge-Kutta step, as Gymnasium.
#[derive(Debug, Clone)]
pub struct Acrobot {
    spec: EnvSpec,
    s: [f64; 4],
    t: u32,
}

impl Default for Acrobot {
    fn default() -> Self {
        Self::new()
    }
}

/// The time derivative of `[theta1, theta2, dtheta1, dtheta2]` under
/// torque `a` (the book's equations).
fn derivs(s: [f64; 4], a: f64) -> [f64; 4] {
    let (m1, m2, l1, lc1, lc2, i1, i2) = (
        LINK_MASS,
        LINK_MASS,
        LINK_LENGTH_1,
        LINK_COM,
        LINK_COM,
        LINK_MOI,
        LINK_MOI,
    );
    let [theta1, theta2, dtheta1, dtheta2] = s;
    let d1 = m1 * lc1 * lc1 + m2 * (l1 * l1 + lc2 * lc2 + 2.0 * l1 * lc2 * theta2.cos()) + i1 + i2;
    let d2 = m2 * (lc2 * lc2 + l1 * lc2 * theta2.cos()) + i2;
    let phi2 = m2 * lc2 * G * (theta1 + theta2 - PI / 2.0).cos();
    let phi1 = -m2 * l1 * lc2 * dtheta2 * dtheta2 * theta2.sin()
        - 2.0 * m2 * l1 * lc2 * dtheta2 * dtheta1 * theta2.sin()
        + (m1 * lc1 + m2 * l1) * G * (theta1 - PI / 2.0).cos()
        + phi2;
    let ddtheta2 = (a + d2 / d1 * phi1 - m2 * l1 * lc2 * dtheta1 * dtheta1 * theta2.sin() - phi2)
        / (m2 * lc2 * lc2 + i2 - d2 * d2 / d1);
    let ddtheta1 = -(d2 * ddtheta2 + phi1) / d1;
    [dtheta1, dtheta2, ddtheta1, ddtheta2]
}

/// One classical Runge-Kutta step of `dt`.
fn rk4(s: [f64; 4], a: f64, dt: f64) -> [f64; 4] {
    let add = |x: [f64; 4], k: [f64; 4], h: f64| std::array::from_fn(|i| x[i] + h * k[i]);
    let k1 = derivs(s, a);
    let k2 = derivs(add(s, k1, dt / 2.0), a);
    let k3 = derivs(add(s, k2, dt / 2.0), a);
    let k4 = derivs(add(s, k3, dt), a);
    std::array::from_fn(|i| s[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
}

/// An angle wrapped into [-pi, pi).
fn wrap(x: f64) -> f64 {
    (x + PI).rem_euclid(2.0 * PI) - PI
}

impl Acrobot {
    /// The task.
    pub fn new() -> Self {
        Acrobot {
            spec: EnvSpec {
                name: "acrobot".into(),
                features: vec![
                    Feature::continuous("cos_theta1", -1.0, 1.0),
                    Feature::continuous("sin_theta1", -1.0, 1.0),
                    Feature::continuous("cos_theta2", -1.0, 1.0),
                    Feature::continuous("sin_theta2", -1.0, 1.0),
                    Feature::continuous("dtheta1", -MAX_VEL_1, MAX_VEL_1).with_unit("rad/s"),
                    Feature::continuous("dtheta2", -MAX_VEL_2, MAX_VEL_2).with_unit("rad/s"),
                ],
                actions: vec!["torque_minus".into(), "torque_zero".into(), "torque_plus".into()],
            },
            s: [0.0; 4],
            t: 0,
        }
    }

    /// The state `[theta1, theta2, dtheta1, dtheta2]`.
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
    /// `step` write): the cosines and sines of both angles, both velocities.
    pub fn observe(&self, obs: &mut Vec<f64>) {
        let [t1, t2, d1, d2] = self.s;
        obs.extend_from_slice(&[t1.cos(), t1.sin(), t2.cos(), t2.sin(), d1, d2]);
    }
}

impl Env for Acrobot {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    fn reset(&mut self, rng: &mut Rng, obs: &mut Vec<f64>) {
        for v in &mut self.s {
            *v = rng.random_range(-0.1..0.1);
        }
        self.t = 0;
        self.observe(obs);
    }

    fn step(&mut self, action: usize, _rng: &mut Rng, obs: &mut Vec<f64>) -> Step {
        let torque = action as f64 - 1.0;
        let n = rk4(self.s, torque, DT);
        self.s = [
            wrap(n[0]),
            wrap(n[1]),
            n[2].clamp(-MAX_VEL_1, MAX_VEL_1),
            n[3].clamp(-MAX_VEL_2, MAX_VEL_2),
        ];
        self.t += 1;
        self.observe(obs);
        let [t1, t2, ..] = self.s;
        if -t1.cos() - (t2 + t1).cos() > 1.0 {
            Step::success(0.0)
        } else if self.t >= MAX_STEPS {
            Step::truncated(-1.0)
        } else {
            Step::running(-1.0)
        }
    }
    fn max_episode_steps(&self) -> Option<usize> {
        Some(MAX_STEPS as usize)
    }
}
