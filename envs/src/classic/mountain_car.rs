//! MountainCar-v0 (Moore 1990, as in Gymnasium): an underpowered car in a
//! valley must swing back and forth to reach the flag on the right hill.
//!
//! Units: position along the track and velocity per step, unitless as in
//! Gymnasium.

use utree::env::{Env, EnvSpec, Feature, Step};
use utree::rng::{Rng, RngExt};

const MIN_POSITION: f64 = -1.2;
const MAX_POSITION: f64 = 0.6;
const MAX_SPEED: f64 = 0.07;
/// The flag.
pub const GOAL_POSITION: f64 = 0.5;
const FORCE: f64 = 0.001;
const GRAVITY: f64 = 0.0025;
/// Steps before the episode is cut.
pub const MAX_STEPS: u32 = 200;

/// MountainCar-v0. Observation: position in [-1.2, 0.6], velocity in
/// [-0.07, 0.07]. Actions: accelerate left, do nothing, accelerate right.
/// Reward -1 every step; the episode terminates (a success) when the car
/// reaches position 0.5, and is truncated after 200 steps. Starts: position
/// uniform in [-0.6, -0.4], velocity 0.
#[derive(Debug, Clone)]
pub struct MountainCar {
    spec: EnvSpec,
    position: f64,
    velocity: f64,
    t: u32,
}

impl Default for MountainCar {
    fn default() -> Self {
        Self::new()
    }
}

impl MountainCar {
    /// The task.
    pub fn new() -> Self {
        MountainCar {
            spec: EnvSpec {
                name: "mountaincar".into(),
                features: vec![
                    Feature::continuous("position", MIN_POSITION, MAX_POSITION),
                    Feature::continuous("velocity", -MAX_SPEED, MAX_SPEED),
                ],
                actions: vec!["left".into(), "none".into(), "right".into()],
            },
            position: 0.0,
            velocity: 0.0,
            t: 0,
        }
    }

    /// Set the state (for tests and replays); the episode's step count
    /// starts over.
    pub fn set_state(&mut self, position: f64, velocity: f64) {
        (self.position, self.velocity, self.t) = (position, velocity, 0);
    }

    /// The state `(position, velocity)`.
    pub fn state(&self) -> (f64, f64) {
        (self.position, self.velocity)
    }

    /// Write the observation of the current state (what `reset` and
    /// `step` write): position, velocity.
    pub fn observe(&self, obs: &mut Vec<f64>) {
        obs.extend_from_slice(&[self.position, self.velocity]);
    }
}

impl Env for MountainCar {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    fn reset(&mut self, rng: &mut Rng, obs: &mut Vec<f64>) {
        self.position = rng.random_range(-0.6..-0.4);
        self.velocity = 0.0;
        self.t = 0;
        self.observe(obs);
    }

    fn step(&mut self, action: usize, _rng: &mut Rng, obs: &mut Vec<f64>) -> Step {
        self.velocity += (action as f64 - 1.0) * FORCE + (3.0 * self.position).cos() * -GRAVITY;
        self.velocity = self.velocity.clamp(-MAX_SPEED, MAX_SPEED);
        self.position = (self.position + self.velocity).clamp(MIN_POSITION, MAX_POSITION);
        if self.position == MIN_POSITION && self.velocity < 0.0 {
            self.velocity = 0.0;
        }
        self.t += 1;
        self.observe(obs);
        if self.position >= GOAL_POSITION && self.velocity >= 0.0 {
            Step::success(-1.0)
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
