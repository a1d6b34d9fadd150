//! The rapier world of the physics football: the bodies and colliders of
//! the walls, the three robots and the ball, the pristine snapshot every
//! episode starts from, and one physics step.
//!
//! Units are SI (metres, seconds, radians, kilograms). Positions are in the
//! world frame (origin at the centre of the field, `+x` toward the right
//! goal, `+y` up); a robot's body frame has `+x` along its heading. rapier2d
//! computes in `f32`: values cross into it with `as f32` and come back with
//! `as f64`.

use super::config::PhysicsConfig;
use super::field::{
    BALL_MASS, BALL_RADIUS, DRIBBLER, GOAL_DEPTH, GOAL_HALF_WIDTH, HALF_LENGTH, HALF_WIDTH, ROBOT_HALF, ROBOT_MASS,
};
use super::Snapshot;
use crate::diff_drive::{DiffDrive, Wheels};
use crate::grid::Opponents;
use parry2d::shape::{Ball as BallShape, Cuboid};
use rapier2d::prelude::*;

/// All the sets of a rapier world: cloning it is a snapshot.
#[derive(Clone)]
struct Sets {
    bodies: RigidBodySet,
    colliders: ColliderSet,
    islands: IslandManager,
    broad_phase: DefaultBroadPhase,
    narrow_phase: NarrowPhase,
    impulse_joints: ImpulseJointSet,
    multibody_joints: MultibodyJointSet,
    ccd: CCDSolver,
    /// Always empty; kept so that a step does not build (and allocate) one.
    soft_bodies: SoftBodySet,
}

/// rapier's solver substeps per physics step (its default is 4). The scene
/// is four bodies that touch little; its contacts (the ball's bounces, the
/// robots' pushes) keep the task's rules with one, and the solver's fixed
/// cost per substep is most of a physics step. See docs/physics/speed.md.
const SOLVER_ITERATIONS: usize = 1;

/// rapier's stabilization (unbiased) iterations per solver substep (its
/// default is 1); none here, for the same reason.
const STABILIZATION_ITERATIONS: usize = 0;

/// Body and collider handles.
#[derive(Debug, Clone, Copy)]
struct Handles {
    robots: [RigidBodyHandle; 3],
    robot_colliders: [ColliderHandle; 3],
    ball: RigidBodyHandle,
    ball_collider: ColliderHandle,
}

/// A point or vector of the world frame, m (or m/s), in rapier's `f32`.
fn v2(x: f64, y: f64) -> Vector {
    Vector::new(x as f32, y as f32)
}

/// The walls, the robots at `(0.3, 0)` (learner) and at their homes, the
/// ball at `(0, 0.3)`, all at rest.
fn build(cfg: &PhysicsConfig) -> (Sets, Handles) {
    let mut bodies = RigidBodySet::new();
    let mut colliders = ColliderSet::new();
    // Walls: a fixed body with thin boxes; the field edge is the inner face.
    let walls = bodies.insert(RigidBodyBuilder::fixed());
    let t = 0.02; // wall half thickness
    let (l, w, gw, gd) = (HALF_LENGTH, HALF_WIDTH, GOAL_HALF_WIDTH, GOAL_DEPTH);
    let mut boxes: Vec<(f64, f64, f64, f64)> = vec![
        // (centre x, centre y, half x, half y)
        (0.0, w + t, l + gd + 2.0 * t, t),
        (0.0, -w - t, l + gd + 2.0 * t, t),
    ];
    for s in [-1.0, 1.0] {
        let side_h = (w - gw) / 2.0;
        // End walls beside the goal mouth.
        boxes.push((s * (l + t), gw + side_h, t, side_h));
        boxes.push((s * (l + t), -(gw + side_h), t, side_h));
        // Pocket: back wall and two side walls.
        boxes.push((s * (l + gd + t), 0.0, t, gw + 2.0 * t));
        boxes.push((s * (l + gd / 2.0), gw + t, gd / 2.0 + t, t));
        boxes.push((s * (l + gd / 2.0), -(gw + t), gd / 2.0 + t, t));
    }
    for (cx, cy, hx, hy) in boxes {
        colliders.insert_with_parent(
            ColliderBuilder::cuboid(hx as f32, hy as f32).translation(v2(cx, cy)),
            walls,
            &mut bodies,
        );
    }
    #[derive(Clone, Copy)]
    enum Lock {
        Free,
        Rotation,
        All,
    }
    let robot = |x: f64, y: f64, lock: Lock, bodies: &mut RigidBodySet, colliders: &mut ColliderSet| {
        let mut b = RigidBodyBuilder::dynamic().translation(v2(x, y)).can_sleep(false);
        match lock {
            Lock::Free => {}
            Lock::Rotation => b = b.lock_rotations(),
            // Static opponents never move, not even when pushed: fixed
            // bodies, which the solver leaves out of its island.
            Lock::All => b = RigidBodyBuilder::fixed().translation(v2(x, y)),
        }
        let h = bodies.insert(b);
        let c = colliders.insert_with_parent(
            ColliderBuilder::cuboid(ROBOT_HALF as f32, ROBOT_HALF as f32)
                .mass(ROBOT_MASS as f32)
                .friction(0.3),
            h,
            bodies,
        );
        (h, c)
    };
    let (learner, lc) = robot(0.3, 0.0, Lock::Free, &mut bodies, &mut colliders);
    let lock = match cfg.opponents {
        Opponents::Static => Lock::All,
        Opponents::Offender => Lock::Rotation,
        Opponents::Midfielder => Lock::Free,
    };
    let (o1, o1c) = robot(cfg.homes[0].0, cfg.homes[0].1, lock, &mut bodies, &mut colliders);
    let (o2, o2c) = robot(cfg.homes[1].0, cfg.homes[1].1, lock, &mut bodies, &mut colliders);
    let ball = bodies.insert(
        RigidBodyBuilder::dynamic()
            .translation(v2(0.0, 0.3))
            .linear_damping(cfg.ball_damping as f32)
            .ccd_enabled(true)
            .can_sleep(false),
    );
    let bc = colliders.insert_with_parent(
        ColliderBuilder::ball(BALL_RADIUS as f32)
            .mass(BALL_MASS as f32)
            .restitution(0.5)
            .friction(0.2),
        ball,
        &mut bodies,
    );
    (
        Sets {
            bodies,
            colliders,
            islands: IslandManager::new(),
            broad_phase: DefaultBroadPhase::default(),
            narrow_phase: NarrowPhase::new(),
            impulse_joints: ImpulseJointSet::new(),
            multibody_joints: MultibodyJointSet::new(),
            ccd: CCDSolver::new(),
            soft_bodies: SoftBodySet::new(),
        },
        Handles {
            robots: [learner, o1, o2],
            robot_colliders: [lc, o1c, o2c],
            ball,
            ball_collider: bc,
        },
    )
}

/// The rapier world: the live sets, the pristine snapshot they are reset
/// from, the pipeline and the handles. Robot `0` is the learner, `1` and
/// `2` the opponents `O1`, `O2`.
pub(super) struct World {
    sets: Sets,
    pristine: Sets,
    pipeline: PhysicsPipeline,
    params: IntegrationParameters,
    h: Handles,
}

impl World {
    /// A world for a checked configuration, its physics step `cfg.physics_dt`.
    pub(super) fn new(cfg: &PhysicsConfig) -> Self {
        let (sets, h) = build(cfg);
        let params = IntegrationParameters {
            dt: cfg.physics_dt as f32,
            num_solver_iterations: SOLVER_ITERATIONS,
            num_internal_stabilization_iterations: STABILIZATION_ITERATIONS,
            ..IntegrationParameters::default()
        };
        World {
            pristine: sets.clone(),
            sets,
            pipeline: PhysicsPipeline::new(),
            params,
            h,
        }
    }

    /// A fresh world from the pristine snapshot (never a used world
    /// teleported back) and a fresh pipeline.
    pub(super) fn restore(&mut self) {
        self.sets = self.pristine.clone();
        self.pipeline = PhysicsPipeline::new();
    }

    /// One physics step of `dt` without gravity (a top view).
    pub(super) fn step(&mut self) {
        let w = &mut self.sets;
        self.pipeline.step(
            Vector::ZERO,
            &self.params,
            &mut w.islands,
            &mut w.broad_phase,
            &mut w.narrow_phase,
            &mut w.bodies,
            &mut w.colliders,
            &mut w.impulse_joints,
            &mut w.multibody_joints,
            &mut w.soft_bodies,
            &mut w.ccd,
            &(),
            &(),
        );
    }

    /// The pose `(x, y, heading)` of a body, m and rad.
    fn pose(&self, h: RigidBodyHandle) -> (f64, f64, f64) {
        let b = &self.sets.bodies[h];
        let t = b.translation();
        (t.x as f64, t.y as f64, b.rotation().angle() as f64)
    }

    /// The ball's centre, m.
    pub(super) fn ball_position(&self) -> (f64, f64) {
        let t = self.sets.bodies[self.h.ball].translation();
        (t.x as f64, t.y as f64)
    }

    /// Poses of the robots and the ball; `held` is the env's.
    pub(super) fn snapshot(&self, held: bool) -> Snapshot {
        let bt = self.sets.bodies[self.h.ball].translation();
        Snapshot {
            robots: [
                self.pose(self.h.robots[0]),
                self.pose(self.h.robots[1]),
                self.pose(self.h.robots[2]),
            ],
            ball: (bt.x as f64, bt.y as f64),
            held,
        }
    }

    /// Place the learner at `(x, y, heading)` and the ball at `(x, y)`.
    pub(super) fn place(&mut self, learner: (f64, f64, f64), ball: (f64, f64)) {
        let b = &mut self.sets.bodies[self.h.robots[0]];
        b.set_position(Pose::new(v2(learner.0, learner.1), learner.2 as f32), true);
        let b = &mut self.sets.bodies[self.h.ball];
        b.set_translation(v2(ball.0, ball.1), true);
    }

    /// Whether the ball touches the learner's dribbler zone (a box
    /// `DRIBBLER.0` wide reaching `DRIBBLER.1` in front of the face),
    /// tested with a parry2d shape query.
    pub(super) fn ball_in_dribbler(&self) -> bool {
        let body = &self.sets.bodies[self.h.robots[0]];
        let zone = Cuboid::new(Vector::new((DRIBBLER.1 / 2.0) as f32, (DRIBBLER.0 / 2.0) as f32));
        let offset = Pose::from_translation(v2(ROBOT_HALF + DRIBBLER.1 / 2.0, 0.0));
        let zone_pose = *body.position() * offset;
        let ball_pose = *self.sets.bodies[self.h.ball].position();
        parry2d::query::intersection_test(&zone_pose, &zone, &ball_pose, &BallShape::new(BALL_RADIUS as f32))
            .map(|i| i.intersecting)
            .unwrap_or(false)
    }

    /// Where a held ball sits (in the dribbler zone, touching the face) and
    /// the learner's heading as a unit vector, world frame.
    fn dribbler_point(&self) -> (Vector, Vector) {
        let body = &self.sets.bodies[self.h.robots[0]];
        let rot = *body.rotation();
        let p = body
            .position()
            .transform_point(v2(ROBOT_HALF + BALL_RADIUS + 0.002, 0.0));
        (p, rot.transform_vector(Vector::new(1.0, 0.0)))
    }

    /// Carry a held ball: put it at the dribbler point with the learner's
    /// velocity.
    pub(super) fn carry_ball(&mut self) {
        let (p, _) = self.dribbler_point();
        let lv = self.sets.bodies[self.h.robots[0]].linvel();
        let b = &mut self.sets.bodies[self.h.ball];
        b.set_translation(p, true);
        b.set_linvel(lv, true);
    }

    /// Release a held ball with the learner's velocity plus `extra` m/s
    /// along its heading.
    pub(super) fn release(&mut self, extra: f64) {
        let (_, fwd) = self.dribbler_point();
        let lv = self.sets.bodies[self.h.robots[0]].linvel();
        let b = &mut self.sets.bodies[self.h.ball];
        b.set_linvel(lv + fwd * extra as f32, true);
    }

    /// Whether the learner or the ball touches a wall or another robot (a
    /// held ball then falls down).
    pub(super) fn held_ball_blocked(&self) -> bool {
        self.touches_obstacle(self.h.robot_colliders[0]) || self.touches_obstacle(self.h.ball_collider)
    }

    /// Whether collider `c` touches a wall or another robot (not the ball,
    /// not the learner itself).
    fn touches_obstacle(&self, c: ColliderHandle) -> bool {
        self.sets.narrow_phase.contact_pairs_with(c).any(|p| {
            let other = if p.collider1 == c { p.collider2 } else { p.collider1 };
            other != self.h.ball_collider && other != self.h.robot_colliders[0] && p.has_any_active_contact()
        })
    }

    /// Set robot `i`'s velocity from its wheel speeds (m/s) for the next
    /// physics step; fixed (static) robots stay put. A body is borrowed
    /// mutably only when its velocity changes: rapier marks every body
    /// borrowed mutably as modified by the user, which invalidates its
    /// solver caches for the next step.
    pub(super) fn drive(&mut self, i: usize, drive: &DiffDrive, wheels: Wheels) {
        let h = self.h.robots[i];
        let b = &self.sets.bodies[h];
        if !b.is_dynamic() {
            return;
        }
        let th = b.rotation().angle() as f64;
        let (vx, vy, w) = drive.world_velocity(th, wheels);
        let (lin, ang) = (v2(vx, vy), w as f32);
        let spins = !b.is_rotation_locked();
        if b.linvel() == lin && (!spins || b.angvel() == ang) {
            return;
        }
        // The body never slides sideways; contacts are left to the physics.
        let b = &mut self.sets.bodies[h];
        b.set_linvel(lin, true);
        if spins {
            b.set_angvel(ang, true);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::field::{GOAL_DEPTH, HALF_LENGTH, HALF_WIDTH};

    /// A ball fired at `speed` m/s from `from` along `dir` (at any opponent
    /// kind's world) stays inside the walls and the pockets at every physics
    /// step for 2 s: it never tunnels through a wall.
    fn stays_in(speed: f64, from: (f64, f64), dir: (f64, f64)) {
        for kind in Opponents::ALL {
            let cfg = PhysicsConfig::new(kind);
            let mut w = World::new(&cfg);
            w.place((-0.5, -0.5, 0.0), from);
            let n = dir.0.hypot(dir.1);
            let b = &mut w.sets.bodies[w.h.ball];
            b.set_linvel(v2(speed * dir.0 / n, speed * dir.1 / n), true);
            for i in 0..(2.0 / cfg.physics_dt) as usize {
                w.step();
                let (x, y) = w.ball_position();
                assert!(
                    x.abs() < HALF_LENGTH + GOAL_DEPTH && y.abs() < HALF_WIDTH,
                    "{kind}: a {speed} m/s ball from {from:?} along {dir:?} left the field at step {i}: ({x}, {y})"
                );
            }
        }
    }

    #[test]
    fn a_fast_ball_does_not_tunnel_through_the_walls() {
        // Faster than a kick from full speed (0.8 + 1.5 m/s).
        for speed in [2.3, 4.0, 8.0] {
            stays_in(speed, (0.0, 0.3), (0.0, 1.0)); // side wall
            stays_in(speed, (0.3, 0.4), (1.0, 0.0)); // end wall beside the goal
            stays_in(speed, (0.3, 0.0), (1.0, 0.0)); // into the right pocket's back wall
            stays_in(speed, (0.3, 0.05), (1.0, 0.9)); // into a pocket's side wall
            stays_in(speed, (0.0, 0.0), (-1.0, -1.0)); // a corner
        }
    }
}
