//! Differential-drive kinematics (the unicycle model) of the physics
//! football robots. Units: metres, seconds, radians. Frames: the body frame
//! has `+x` along the heading and `+y` to the robot's left; the world frame
//! is the field's.
//!
//! Two wheels on the body's lateral axis, `track` apart, with linear rim
//! speeds `vl` (left) and `vr` (right):
//! `v = (vl + vr) / 2` along the heading and `w = (vr - vl) / track`.

use nalgebra::{Matrix2, Vector2};
use serde::{Deserialize, Serialize};

/// Wheel speeds `(vl, vr)`, m/s.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Wheels {
    /// Left wheel rim speed, m/s.
    pub left: f64,
    /// Right wheel rim speed, m/s.
    pub right: f64,
}

impl Wheels {
    /// Wheel speeds `(left, right)`.
    pub const fn new(left: f64, right: f64) -> Self {
        Wheels { left, right }
    }
}

/// A differential-drive base with speed and acceleration limits.
///
/// Defaults (docs/rules/physics-football.md): track 0.075 m, `|v| <= 0.8 m/s` per
/// wheel, wheel acceleration `<= 2.0 m/s^2`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DiffDrive {
    /// Distance between the wheels, m.
    pub track: f64,
    /// Wheel speed limit, m/s.
    pub max_speed: f64,
    /// Wheel acceleration limit, m/s^2.
    pub max_accel: f64,
}

impl Default for DiffDrive {
    fn default() -> Self {
        DiffDrive {
            track: 0.075,
            max_speed: 0.8,
            max_accel: 2.0,
        }
    }
}

impl DiffDrive {
    /// The linear map from wheel speeds `(vl, vr)` to body twist `(v, w)`.
    pub fn wheel_to_twist(&self) -> Matrix2<f64> {
        Matrix2::new(0.5, 0.5, -1.0 / self.track, 1.0 / self.track)
    }

    /// Body twist `(v, w)` (m/s along the heading, rad/s counter-clockwise)
    /// of wheel speeds.
    pub fn twist(&self, w: Wheels) -> (f64, f64) {
        let t = self.wheel_to_twist() * Vector2::new(w.left, w.right);
        (t.x, t.y)
    }

    /// Wheel speeds of a body twist (the inverse map).
    pub fn wheels_for(&self, v: f64, omega: f64) -> Wheels {
        let inv = self
            .wheel_to_twist()
            .try_inverse()
            .expect("a track > 0 gives an invertible map");
        let w = inv * Vector2::new(v, omega);
        Wheels::new(w.x, w.y)
    }

    /// Move the commanded wheel speeds toward `target` for `dt` seconds:
    /// each wheel changes by at most `max_accel * dt` and ends within
    /// `[-max_speed, max_speed]`.
    pub fn step_toward(&self, current: Wheels, target: Wheels, dt: f64) -> Wheels {
        let dv = self.max_accel * dt;
        let go = |c: f64, t: f64| {
            let t = t.clamp(-self.max_speed, self.max_speed);
            (c + (t - c).clamp(-dv, dv)).clamp(-self.max_speed, self.max_speed)
        };
        Wheels::new(go(current.left, target.left), go(current.right, target.right))
    }

    /// World-frame velocity `(vx, vy, w)` of a robot heading `theta` (rad).
    pub fn world_velocity(&self, theta: f64, w: Wheels) -> (f64, f64, f64) {
        let (v, omega) = self.twist(w);
        (v * theta.cos(), v * theta.sin(), omega)
    }

    /// Exact unicycle integration of the pose `(x, y, theta)` over `dt` at
    /// constant wheel speeds (an arc, or a line when `w = 0`).
    pub fn integrate(&self, pose: (f64, f64, f64), w: Wheels, dt: f64) -> (f64, f64, f64) {
        let (x, y, th) = pose;
        let (v, omega) = self.twist(w);
        if omega.abs() < 1e-12 {
            return (x + v * dt * th.cos(), y + v * dt * th.sin(), th);
        }
        let r = v / omega;
        let th2 = th + omega * dt;
        (x + r * (th2.sin() - th.sin()), y - r * (th2.cos() - th.cos()), th2)
    }

    /// Radius of the arc driven at wheel speeds `w` (infinite on a straight
    /// line): `R = (track / 2) (vr + vl) / (vr - vl)`.
    pub fn arc_radius(&self, w: Wheels) -> f64 {
        let (v, omega) = self.twist(w);
        if omega == 0.0 {
            f64::INFINITY
        } else {
            v / omega
        }
    }
}

/// Wrap an angle to `(-pi, pi]`.
pub fn wrap_angle(a: f64) -> f64 {
    let mut a = a % std::f64::consts::TAU;
    if a <= -std::f64::consts::PI {
        a += std::f64::consts::TAU;
    } else if a > std::f64::consts::PI {
        a -= std::f64::consts::TAU;
    }
    a
}

#[cfg(test)]
mod tests {
    use super::*;

    const D: DiffDrive = DiffDrive {
        track: 0.075,
        max_speed: 0.8,
        max_accel: 2.0,
    };

    #[test]
    fn equal_wheels_drive_straight() {
        let (v, w) = D.twist(Wheels::new(0.5, 0.5));
        assert_eq!((v, w), (0.5, 0.0));
        let p = D.integrate((0.1, 0.2, 0.3), Wheels::new(0.5, 0.5), 2.0);
        assert!((p.0 - (0.1 + 1.0 * 0.3f64.cos())).abs() < 1e-12);
        assert!((p.1 - (0.2 + 1.0 * 0.3f64.sin())).abs() < 1e-12);
        assert_eq!(p.2, 0.3);
        assert_eq!(D.arc_radius(Wheels::new(0.5, 0.5)), f64::INFINITY);
    }

    #[test]
    fn opposite_wheels_spin_in_place() {
        let (v, w) = D.twist(Wheels::new(-0.4, 0.4));
        assert_eq!(v, 0.0);
        assert!((w - 0.8 / 0.075).abs() < 1e-12);
        let p = D.integrate((0.0, 0.0, 0.0), Wheels::new(-0.4, 0.4), 0.1);
        assert!(p.0.abs() < 1e-12 && p.1.abs() < 1e-12);
        assert!((p.2 - 0.8 / 0.075 * 0.1).abs() < 1e-12);
    }

    #[test]
    fn arc_radius_matches_the_unicycle_model() {
        let w = Wheels::new(0.3, 0.5);
        let r = D.arc_radius(w);
        assert!((r - 0.075 / 2.0 * (0.5 + 0.3) / (0.5 - 0.3)).abs() < 1e-12);
        // Integrating in small steps stays on the circle of that radius
        // centred left of the start pose.
        let (cx, cy) = (0.0, r);
        let mut p = (0.0, 0.0, 0.0);
        for _ in 0..1000 {
            p = D.integrate(p, w, 0.001);
            let d = ((p.0 - cx).powi(2) + (p.1 - cy).powi(2)).sqrt();
            assert!((d - r).abs() < 1e-9, "off the arc by {}", d - r);
        }
        // Round trip of the wheel/twist map.
        let (v, om) = D.twist(w);
        let back = D.wheels_for(v, om);
        assert!((back.left - 0.3).abs() < 1e-12 && (back.right - 0.5).abs() < 1e-12);
    }

    #[test]
    fn speed_and_acceleration_limits() {
        let dt = 1.0 / 60.0;
        let mut w = Wheels::default();
        let target = Wheels::new(2.0, -2.0);
        let mut steps = 0;
        while (w.left - 0.8).abs() > 1e-9 || (w.right + 0.8).abs() > 1e-9 {
            let n = D.step_toward(w, target, dt);
            assert!((n.left - w.left).abs() <= 2.0 * dt + 1e-12);
            assert!((n.right - w.right).abs() <= 2.0 * dt + 1e-12);
            assert!(n.left.abs() <= 0.8 && n.right.abs() <= 0.8);
            w = n;
            steps += 1;
            assert!(steps < 100);
        }
        // 0.8 m/s at 2 m/s^2 takes 0.4 s = 24 physics steps.
        assert_eq!(steps, 24);
        // Stopping: straight to zero within the limit.
        let s = D.step_toward(Wheels::new(0.01, -0.01), Wheels::default(), dt);
        assert_eq!(s, Wheels::default());
    }

    #[test]
    fn angles_wrap_to_minus_pi_pi() {
        use std::f64::consts::PI;
        assert_eq!(wrap_angle(PI), PI);
        assert!((wrap_angle(-PI) - PI).abs() < 1e-12);
        assert!((wrap_angle(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-12);
        assert!((wrap_angle(-7.0) - (-7.0 + 2.0 * PI)).abs() < 1e-12);
    }
}
