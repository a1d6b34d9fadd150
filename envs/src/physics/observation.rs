//! What the learner observes: the feature spec of a configuration, the
//! state [`Snapshot`], and the observation written from a snapshot with its
//! noise.
//!
//! Positions and distances are in metres, angles in radians in `[-pi, pi]`:
//! the absolute group in the world frame (origin at the centre of the field,
//! `+x` toward the right goal, `+y` up), the egocentric group's bearings
//! counter-clockwise from the learner's heading (its body frame). Odometry
//! is in m/s (wheel speeds, forward speed) and rad/s (spin).

use super::config::{ObsGroups, PhysicsConfig};
use super::field::{GOAL_DEPTH, HALF_LENGTH, HALF_WIDTH};
use super::{gaussian, ACTIONS};
use crate::diff_drive::{wrap_angle, Wheels};
use serde::{Deserialize, Serialize};
use utree::env::{EnvSpec, Feature};
use utree::Rng;

/// A snapshot of the physics football for rendering and tests.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Snapshot {
    /// Robot poses `(x, y, heading)`, m and rad, world frame: learner, O1, O2.
    pub robots: [(f64, f64, f64); 3],
    /// Ball centre `(x, y)`, m, world frame.
    pub ball: (f64, f64),
    /// Whether the learner holds the ball.
    pub held: bool,
}

/// The observation spec of a configuration: the features in the order
/// [`PhysicsFootball`](super::PhysicsFootball) writes them, with their units and ranges.
pub fn physics_spec(cfg: &PhysicsConfig) -> EnvSpec {
    use std::f64::consts::PI;
    let xb = HALF_LENGTH + GOAL_DEPTH;
    let mut f = Vec::new();
    if cfg.obs != ObsGroups::Egocentric {
        f.push(Feature::continuous("learner_x", -xb, xb).with_unit("m"));
        f.push(Feature::continuous("learner_y", -HALF_WIDTH, HALF_WIDTH).with_unit("m"));
        f.push(Feature::continuous("learner_heading", -PI, PI).with_unit("rad"));
        f.push(Feature::continuous("ball_x", -xb, xb).with_unit("m"));
        f.push(Feature::continuous("ball_y", -HALF_WIDTH, HALF_WIDTH).with_unit("m"));
        f.push(Feature::discrete("ball_held", 0, 1));
        f.push(Feature::continuous("o1_x", -xb, xb).with_unit("m"));
        f.push(Feature::continuous("o1_y", -HALF_WIDTH, HALF_WIDTH).with_unit("m"));
        f.push(Feature::continuous("o2_x", -xb, xb).with_unit("m"));
        f.push(Feature::continuous("o2_y", -HALF_WIDTH, HALF_WIDTH).with_unit("m"));
    }
    if cfg.obs != ObsGroups::Absolute {
        let dmax = 2.0 * (xb * xb + HALF_WIDTH * HALF_WIDTH).sqrt();
        for what in ["ball", "goal", "opponent"] {
            f.push(Feature::continuous(format!("{what}_dist"), 0.0, dmax).with_unit("m"));
            f.push(Feature::continuous(format!("{what}_bearing"), -PI, PI).with_unit("rad"));
        }
    }
    if cfg.odometry {
        let v = cfg.drive.max_speed;
        if cfg.twist {
            let w = 2.0 * v / cfg.drive.track;
            f.push(Feature::continuous("speed", -v, v).with_unit("m/s"));
            f.push(Feature::continuous("spin", -w, w).with_unit("rad/s"));
        } else {
            f.push(Feature::continuous("wheel_left", -v, v).with_unit("m/s"));
            f.push(Feature::continuous("wheel_right", -v, v).with_unit("m/s"));
        }
    }
    EnvSpec {
        name: format!("physics-football-{}", cfg.opponents),
        features: f,
        actions: ACTIONS.iter().map(|s| s.to_string()).collect(),
    }
}

/// Write the observation of `s` for `cfg`, the learner's wheel speeds
/// `wheels` (m/s) read as odometry; noise is drawn from `rng` only where
/// its standard deviation is positive, in feature order.
pub(super) fn observe(cfg: &PhysicsConfig, s: &Snapshot, wheels: Wheels, rng: &mut Rng, obs: &mut Vec<f64>) {
    let pn = cfg.position_noise;
    let an = cfg.angle_noise;
    let mut n = |sd: f64| if sd > 0.0 { sd * gaussian(rng) } else { 0.0 };
    let (lx, ly, lh) = s.robots[0];
    if cfg.obs != ObsGroups::Egocentric {
        obs.push(lx + n(pn));
        obs.push(ly + n(pn));
        obs.push(wrap_angle(lh + n(an)));
        obs.push(s.ball.0 + n(pn));
        obs.push(s.ball.1 + n(pn));
        obs.push(s.held as u8 as f64);
        for r in &s.robots[1..] {
            obs.push(r.0 + n(pn));
            obs.push(r.1 + n(pn));
        }
    }
    if cfg.obs != ObsGroups::Absolute {
        let rel = |x: f64, y: f64| {
            let (dx, dy) = (x - lx, y - ly);
            ((dx * dx + dy * dy).sqrt(), wrap_angle(dy.atan2(dx) - lh))
        };
        let near = s.robots[1..]
            .iter()
            .map(|r| rel(r.0, r.1))
            .min_by(|a, b| a.0.total_cmp(&b.0))
            .unwrap();
        for (d, b) in [rel(s.ball.0, s.ball.1), rel(-HALF_LENGTH, 0.0), near] {
            obs.push((d + n(pn)).max(0.0));
            obs.push(wrap_angle(b + n(an)));
        }
    }
    if cfg.odometry {
        let w = wheels;
        if cfg.twist {
            let (v, spin) = cfg.drive.twist(w);
            obs.push(v);
            obs.push(spin);
        } else {
            obs.push(w.left);
            obs.push(w.right);
        }
    }
}
