//! The field, the ball and the robots: sizes and masses.
//!
//! Units are SI (metres, kilograms). Positions are given in the world
//! frame: origin at the centre of the field, `+x` toward the right goal,
//! `+y` up (see docs/rules/physics-football.md, "The world").

/// Half length of the field along x, m.
pub const HALF_LENGTH: f64 = 0.75;
/// Half width of the field along y, m.
pub const HALF_WIDTH: f64 = 0.65;
/// Half width of a goal mouth, m.
pub const GOAL_HALF_WIDTH: f64 = 0.20;
/// Depth of a goal pocket, m.
pub const GOAL_DEPTH: f64 = 0.10;
/// Ball radius, m.
pub const BALL_RADIUS: f64 = 0.02135;
/// Ball mass, kg.
pub const BALL_MASS: f64 = 0.046;
/// Half side of a robot's square body, m.
pub const ROBOT_HALF: f64 = 0.0375;
/// Robot mass, kg.
pub const ROBOT_MASS: f64 = 0.2;
/// Dribbler zone: width across the face and reach in front of it, m, in the
/// learner's body frame (`+x` along its heading).
pub const DRIBBLER: (f64, f64) = (0.05, 0.03);
