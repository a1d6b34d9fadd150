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
}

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
            // Static opponents never move, not even when pushed.
            Lock::All => b = b.lock_rotations().lock_translations(),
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
            &mut SoftBodySet::new(),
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
    /// physics step; robots locked in place stay put.
    pub(super) fn drive(&mut self, i: usize, drive: &DiffDrive, wheels: Wheels) {
        let b = &mut self.sets.bodies[self.h.robots[i]];
        if b.locked_axes().contains(LockedAxes::TRANSLATION_LOCKED) {
            return;
        }
        let th = b.rotation().angle() as f64;
        let (vx, vy, w) = drive.world_velocity(th, wheels);
        // The body never slides sideways; contacts are left to the physics.
        b.set_linvel(v2(vx, vy), true);
        if !b.is_rotation_locked() {
            b.set_angvel(w as f32, true);
        }
    }
}
