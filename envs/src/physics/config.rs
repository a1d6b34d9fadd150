//! The configuration of the physics football: opponents, observation
//! groups, physics and control steps, ball, kick, noise, odometry; its
//! builder methods and its range check.
//!
//! Units are SI (metres, seconds, radians); the defaults are those of
//! docs/rules/physics-football.md.

use super::field::{HALF_LENGTH, HALF_WIDTH};
use crate::diff_drive::DiffDrive;
use crate::grid::Opponents;
use serde::{Deserialize, Serialize};
use utree::{Error, Result};

/// Which observation features the learner sees.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ObsGroups {
    /// Field-frame positions and heading (10 features).
    Absolute,
    /// Distances and bearings from the learner (6 features).
    Egocentric,
    /// Both groups (16 features; **default**).
    Both,
}

impl ObsGroups {
    /// Parse `absolute`, `egocentric` or `both`.
    pub fn parse(s: &str) -> Result<Self> {
        match s.to_ascii_lowercase().as_str() {
            "absolute" => Ok(ObsGroups::Absolute),
            "egocentric" => Ok(ObsGroups::Egocentric),
            "both" => Ok(ObsGroups::Both),
            _ => Err(Error::param("obs", s, "use absolute, egocentric or both")),
        }
    }
}

/// Physics football configuration. Defaults are those of
/// docs/rules/physics-football.md: physics step 1/30 s, 3 physics steps per
/// 0.1 s control step, truncation after 600 control steps, ball damping
/// 0.8 1/s, kick 1.5 m/s, opponent homes `(-0.214, -0.26)` and
/// `(-0.214, 0.26)` (m, world frame), both observation groups, no noise.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PhysicsConfig {
    /// Opponent kind.
    pub opponents: Opponents,
    /// Observation groups.
    pub obs: ObsGroups,
    /// Physics step, s.
    pub physics_dt: f64,
    /// Physics steps per control step.
    pub substeps: usize,
    /// Control steps after which an episode is truncated.
    pub max_steps: u32,
    /// Ball linear damping (rolling friction), 1/s.
    pub ball_damping: f64,
    /// Speed added to a kicked ball along the heading, m/s.
    pub kick_speed: f64,
    /// Wheel limits of every robot.
    pub drive: DiffDrive,
    /// Opponent homes `[(x, y); 2]`, m.
    pub homes: [(f64, f64); 2],
    /// Standard deviation of Gaussian noise on observed positions and
    /// distances, m (0 = off).
    pub position_noise: f64,
    /// Standard deviation of Gaussian noise on observed angles, rad (0 = off).
    pub angle_noise: f64,
    /// Standard deviation of multiplicative noise on commanded wheel speeds
    /// (0 = off; 0.1 = 10%).
    pub wheel_noise: f64,
    /// Also observe the learner's own wheel speeds `wheel_left`,
    /// `wheel_right` (m/s, what a real robot reads from its encoders).
    /// **Not in the rules' observation** (default `false`): without them a
    /// spin's momentum is hidden (a full-speed spin, 10.7 rad/s, needs
    /// 0.2 s and about 1.07 rad to stop), so the task is partially observed.
    #[serde(default)]
    pub odometry: bool,
    /// With [`odometry`](Self::odometry), observe the same wheel speeds as
    /// the body twist instead: `speed` `v = (vl + vr) / 2` (m/s, along the
    /// heading) and `spin` `w = (vr - vl) / track` (rad/s, counter-clockwise).
    /// The information is the same; a tree's axis-aligned splits then cut the
    /// spin rate directly, where with wheel speeds they must staircase the
    /// diagonal `vr - vl`. Default `false`.
    #[serde(default)]
    pub twist: bool,
}

impl PhysicsConfig {
    /// Defaults for an opponent kind.
    pub fn new(opponents: Opponents) -> Self {
        PhysicsConfig {
            opponents,
            obs: ObsGroups::Both,
            physics_dt: 1.0 / 30.0,
            substeps: 3,
            max_steps: 600,
            ball_damping: 0.8,
            kick_speed: 1.5,
            drive: DiffDrive::default(),
            homes: [(-0.214, -0.26), (-0.214, 0.26)],
            position_noise: 0.0,
            angle_noise: 0.0,
            wheel_noise: 0.0,
            odometry: false,
            twist: false,
        }
    }

    /// Set the observation groups.
    pub fn obs(mut self, obs: ObsGroups) -> Self {
        self.obs = obs;
        self
    }

    /// Also observe the learner's wheel speeds (see [`PhysicsConfig::odometry`]).
    pub fn odometry(mut self, on: bool) -> Self {
        self.odometry = on;
        self
    }

    /// Observe odometry as the body twist `speed`, `spin` (see
    /// [`PhysicsConfig::twist`]); turns odometry on.
    pub fn twist_odometry(mut self) -> Self {
        self.odometry = true;
        self.twist = true;
        self
    }

    /// Check the ranges.
    pub fn validate(&self) -> Result<()> {
        if !(self.physics_dt > 0.0 && self.physics_dt <= 0.1) {
            return Err(Error::param(
                "physics_dt",
                self.physics_dt,
                "use a step in (0, 0.1] s (default 1/30)",
            ));
        }
        if self.substeps == 0 {
            return Err(Error::param(
                "substeps",
                0,
                "a control step needs at least one physics step (default 3)",
            ));
        }
        if self.max_steps == 0 {
            return Err(Error::param(
                "max_steps",
                0,
                "episodes need at least one control step (default 600)",
            ));
        }
        for (name, v) in [
            ("drive.track", self.drive.track),
            ("drive.max_speed", self.drive.max_speed),
            ("drive.max_accel", self.drive.max_accel),
        ] {
            if !(v > 0.0 && v.is_finite()) {
                return Err(Error::param(name, v, "must be a finite number > 0"));
            }
        }
        for (name, v) in [
            ("ball_damping", self.ball_damping),
            ("kick_speed", self.kick_speed),
            ("position_noise", self.position_noise),
            ("angle_noise", self.angle_noise),
            ("wheel_noise", self.wheel_noise),
        ] {
            if !(v >= 0.0 && v.is_finite()) {
                return Err(Error::param(name, v, "must be a finite number >= 0"));
            }
        }
        for (i, &(x, y)) in self.homes.iter().enumerate() {
            if x.abs() > HALF_LENGTH - 0.1 || y.abs() > HALF_WIDTH - 0.1 {
                return Err(Error::param(
                    "homes",
                    format!("O{} = ({x}, {y})", i + 1),
                    "homes must lie on the field at least 0.10 m from the walls",
                ));
            }
        }
        Ok(())
    }
}
