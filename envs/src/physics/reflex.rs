//! A hand-written reflex controller for the physics football: a reference
//! for what a memoryless policy on the egocentric observation achieves.
//!
//! Distances are in metres, bearings in radians counter-clockwise from the
//! learner's heading (its body frame), speeds in m/s and rad/s.

use super::config::PhysicsConfig;
use super::field::{BALL_RADIUS, DRIBBLER, ROBOT_HALF};
use super::observation::physics_spec;
use super::play_frozen;
use crate::diff_drive::{DiffDrive, Wheels};
use utree::env::EnvSpec;
use utree::policy::Policy;
use utree::{Error, Result, Rng};

/// A hand-written reflex controller for the physics football: a reference
/// for what a memoryless policy on the observation achieves, not a learner.
///
/// It turns toward the ball (toward the left goal's centre once the ball is
/// held), brakes with `Grab` when the turn would carry it past the bearing,
/// drives `Forward` when aligned, brakes early enough to stop at the ball,
/// grabs it, turns to the goal and kicks (or carries the ball on while the
/// goal is farther than [`kick_distance`](Self::kick_distance)). With
/// [`PhysicsConfig::odometry`] it predicts a spin's stopping angle from the
/// wheel speeds (a full-speed spin needs about 1.07 rad to stop) and the
/// braking distance from the forward speed; without, it brakes by a fixed
/// bearing margin.
///
/// Being memoryless and the task deterministic against static opponents, it
/// can fall into a loop (turn left, brake, turn right, brake, ... around a
/// bearing its 0.5-rad turn steps cannot hit) that lasts to the end of the
/// episode; play it with a small exploration rate
/// ([`play`](Self::play)'s `epsilon`) to break such loops.
#[derive(Debug, Clone)]
pub struct ReflexController {
    spec: EnvSpec,
    held: Option<usize>,
    ball: (usize, usize),
    goal: (usize, usize),
    /// Indices of the odometry features and whether they are the twist.
    wheels: Option<(usize, usize, bool)>,
    drive: DiffDrive,
    /// Bearing tolerance for driving, rad (default 0.3).
    pub tolerance: f64,
    /// Bearing above which a spin is braked when no odometry is observed,
    /// rad (default 0.5).
    pub brake: f64,
    /// Kick a held, aligned ball only when the goal's centre is nearer than
    /// this, m, else carry it on (default infinite: always kick; 0 = always
    /// carry it into the pocket).
    pub kick_distance: f64,
}

impl ReflexController {
    /// A controller for a configuration; needs the egocentric group.
    pub fn new(cfg: &PhysicsConfig) -> Result<Self> {
        let spec = physics_spec(cfg);
        let ix = |n: &str| {
            spec.feature_index(n)
                .ok_or_else(|| Error::param("obs", n, "the reflex controller needs the egocentric observation group"))
        };
        Ok(ReflexController {
            held: spec.feature_index("ball_held"),
            ball: (ix("ball_dist")?, ix("ball_bearing")?),
            goal: (ix("goal_dist")?, ix("goal_bearing")?),
            wheels: match (spec.feature_index("wheel_left"), spec.feature_index("wheel_right")) {
                (Some(l), Some(r)) => Some((l, r, false)),
                _ => spec
                    .feature_index("speed")
                    .zip(spec.feature_index("spin"))
                    .map(|(v, w)| (v, w, true)),
            },
            drive: cfg.drive,
            tolerance: 0.3,
            brake: 0.5,
            kick_distance: f64::INFINITY,
            spec,
        })
    }

    /// Play `episodes` episodes of `cfg` with this controller, taking a
    /// uniformly random action with probability `epsilon` at every step
    /// (drawn from `act_rng`; 0 = the controller alone): returns the goals,
    /// the own goals and the control steps taken.
    pub fn play(
        &self,
        cfg: PhysicsConfig,
        episodes: usize,
        epsilon: f64,
        rng: &mut Rng,
        act_rng: &mut Rng,
    ) -> Result<(usize, usize, usize)> {
        play_frozen(cfg, self, episodes, epsilon, rng, act_rng)
    }

    /// The action for an observation (of the configuration's spec).
    pub fn action(&self, o: &[f64]) -> usize {
        // A held ball sits in the dribbler zone, about 0.06 m ahead.
        let reach = ROBOT_HALF + DRIBBLER.1 + BALL_RADIUS;
        let held = match self.held {
            Some(i) => o[i] > 0.5,
            None => o[self.ball.0] < reach && o[self.ball.1].abs() < 0.5,
        };
        let (d, b) = if held {
            (o[self.goal.0], o[self.goal.1])
        } else {
            (o[self.ball.0], o[self.ball.1])
        };
        let (fwd, left, right, grab, kick) = (0, 2, 3, 4, 5);
        // Forward speed, m/s (unknown without odometry: assume at rest).
        let mut v = 0.0;
        if let Some((i, j, twist)) = self.wheels {
            let (speed, w) = if twist {
                (o[i], o[j])
            } else {
                self.drive.twist(Wheels::new(o[i], o[j]))
            };
            v = speed.max(0.0);
            // Both wheels brake at max_accel: the spin decelerates at
            // 2 a / track; one control step of reaction on top.
            let alpha = 2.0 * self.drive.max_accel / self.drive.track;
            let stop = w * w / (2.0 * alpha) + w.abs() * 0.05;
            if w * b > 0.0 && stop >= b.abs() - 0.05 {
                return grab;
            }
            if b.abs() > self.tolerance {
                return if b > 0.0 { left } else { right };
            }
            if w.abs() > 1.0 {
                return grab;
            }
        } else {
            if b.abs() > self.brake {
                return if b > 0.0 { left } else { right };
            }
            if b.abs() > self.tolerance {
                return grab;
            }
        }
        if held {
            return if d < self.kick_distance { kick } else { fwd };
        }
        // Braking distance v^2 / (2 a) plus one control step of reaction.
        let braking = v * v / (2.0 * self.drive.max_accel) + v * 0.1;
        if d > reach + braking + 0.01 {
            fwd
        } else {
            grab
        }
    }
}

/// The controller as a [`Policy`]: it acts and never learns.
impl Policy for ReflexController {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }
    fn act(&self, obs: &[f64]) -> Result<usize> {
        self.spec.check_observation(obs)?;
        Ok(self.action(obs))
    }
    fn action_values(&self, obs: &[f64]) -> Result<Option<&[f64]>> {
        self.spec.check_observation(obs)?;
        Ok(None)
    }
}
