//! A shaping potential for the physics football (see
//! [`Shaped`](utree::learn::Shaped)).

use super::field::HALF_LENGTH;
use utree::env::EnvSpec;
use utree::{Error, Result};

/// A shaping potential for the physics football (see [`Shaped`](utree::learn::Shaped)):
/// `phi(s) = -(w_ball * |learner - ball| + w_goal * |ball - left goal|)`,
/// distances in metres. It pulls the learner to the ball and the ball to
/// the goal; being potential-based, it leaves the task's optimal policies
/// unchanged. Reads the egocentric features when the [`EnvSpec`] has them (the
/// ball-to-goal distance by the law of cosines), else the absolute ones.
pub fn approach_potential(spec: &EnvSpec, w_ball: f64, w_goal: f64) -> Result<utree::learn::Potential> {
    // Distances on the pitch are a few metres: a weight past this bound
    // makes the shaped reward overflow what the learners accept.
    const MAX_WEIGHT: f64 = 1e9;
    for (name, w) in [("shaping.ball", w_ball), ("shaping.goal", w_goal)] {
        if !(w.is_finite() && w.abs() <= MAX_WEIGHT) {
            return Err(Error::param(
                name,
                w,
                format!("a shaping weight must be a finite number within ±{MAX_WEIGHT:e} (per metre of distance)"),
            ));
        }
    }
    let ix = |n: &str| spec.feature_index(n);
    if let (Some(bd), Some(bb), Some(gd), Some(gb)) =
        (ix("ball_dist"), ix("ball_bearing"), ix("goal_dist"), ix("goal_bearing"))
    {
        return Ok(utree::learn::Potential::new(move |o: &[f64]| {
            let (db, dg) = (o[bd], o[gd]);
            let d_bg = (db * db + dg * dg - 2.0 * db * dg * (o[bb] - o[gb]).cos())
                .max(0.0)
                .sqrt();
            -(w_ball * db + w_goal * d_bg)
        }));
    }
    if let (Some(lx), Some(ly), Some(bx), Some(by)) = (ix("learner_x"), ix("learner_y"), ix("ball_x"), ix("ball_y")) {
        return Ok(utree::learn::Potential::new(move |o: &[f64]| {
            let d_rb = (o[lx] - o[bx]).hypot(o[ly] - o[by]);
            let d_bg = (o[bx] + HALF_LENGTH).hypot(o[by]);
            -(w_ball * d_rb + w_goal * d_bg)
        }));
    }
    Err(Error::param(
        "potential",
        &spec.name,
        "needs the ball and goal features of the egocentric group or the positions of the absolute group",
    ))
}
