//! Physics football: the grid football carried over to rigid-body physics
//! (rapier2d) and differential-drive robots, exactly as
//! `shared/spec/physics-football.md` defines it.
//!
//! Units are SI (metres, seconds, radians, kilograms). The world frame has
//! its origin at the centre of the field, `+x` toward the right goal (the
//! learner attacks the **left** goal, behind `x = -0.75`), `+y` up. A
//! robot's body frame has `+x` along its heading.

use crate::diff_drive::{wrap_angle, DiffDrive, Wheels};
use crate::grid::Opponents;
use parry2d::shape::{Ball as BallShape, Cuboid};
use rand::RngExt;
use rapier2d::prelude::*;
use serde::{Deserialize, Serialize};
use utree::env::{Env, EnvSpec, Feature, Status, Step};
use utree::{Error, Result, Rng};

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
/// Dribbler zone: width across the face and reach in front of it, m.
pub const DRIBBLER: (f64, f64) = (0.05, 0.03);

/// The learner's actions, in index order (spec table). `Grab` brakes to
/// `(0, 0)` and catches for the whole control step: a free ball that touches
/// the dribbler zone at any of the step's physics steps becomes held.
/// `Kick` releases a held ball at the start of its step.
pub const ACTIONS: [&str; 6] = ["Forward", "Backward", "TurnLeft", "TurnRight", "Grab", "Kick"];

/// Wheel targets `(vl, vr)` of the six actions, m/s.
fn action_targets(a: usize) -> Wheels {
    match a {
        0 => Wheels::new(0.8, 0.8),
        1 => Wheels::new(-0.8, -0.8),
        2 => Wheels::new(-0.4, 0.4),
        3 => Wheels::new(0.4, -0.4),
        _ => Wheels::new(0.0, 0.0),
    }
}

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

/// Physics football configuration. Defaults are the spec's: physics step
/// 1/60 s, 6 physics steps per 0.1 s control step, truncation after 600
/// control steps, ball damping 0.8 1/s, kick 1.5 m/s, opponent homes
/// `(-0.214, -0.26)` and `(-0.214, 0.26)`, both observation groups, no noise.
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
    /// **Not in the spec's observation** (default `false`): without them a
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
            physics_dt: 1.0 / 60.0,
            substeps: 6,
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
                "use a step in (0, 0.1] s (default 1/60)",
            ));
        }
        if self.substeps == 0 {
            return Err(Error::param(
                "substeps",
                0,
                "a control step needs at least one physics step (default 6)",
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

/// The observation spec of a configuration.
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

/// All the sets of a rapier world: cloning it is a snapshot.
#[derive(Clone)]
struct World {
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

fn v2(x: f64, y: f64) -> Vector {
    Vector::new(x as f32, y as f32)
}

fn build_world(cfg: &PhysicsConfig) -> (World, Handles) {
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
        World {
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

/// A snapshot of the physics football for rendering and tests.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Snapshot {
    /// Robot poses `(x, y, heading)`: learner, O1, O2.
    pub robots: [(f64, f64, f64); 3],
    /// Ball position.
    pub ball: (f64, f64),
    /// Whether the learner holds the ball.
    pub held: bool,
}

/// The physics football environment.
pub struct PhysicsFootball {
    cfg: PhysicsConfig,
    spec: EnvSpec,
    world: World,
    pristine: World,
    pipeline: PhysicsPipeline,
    params: IntegrationParameters,
    h: Handles,
    wheels: [Wheels; 3],
    targets: [Wheels; 3],
    noise: [f64; 3],
    held: bool,
    steps: u32,
}

impl std::fmt::Debug for PhysicsFootball {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PhysicsFootball")
            .field("cfg", &self.cfg)
            .field("state", &self.snapshot())
            .field("steps", &self.steps)
            .finish()
    }
}

impl PhysicsFootball {
    /// A physics football with a checked configuration.
    pub fn new(cfg: PhysicsConfig) -> Result<Self> {
        cfg.validate()?;
        let (world, h) = build_world(&cfg);
        let params = IntegrationParameters {
            dt: cfg.physics_dt as f32,
            ..IntegrationParameters::default()
        };
        Ok(PhysicsFootball {
            spec: physics_spec(&cfg),
            pristine: world.clone(),
            world,
            pipeline: PhysicsPipeline::new(),
            params,
            h,
            wheels: [Wheels::default(); 3],
            targets: [Wheels::default(); 3],
            noise: [1.0; 3],
            held: false,
            steps: 0,
            cfg,
        })
    }

    /// Defaults for an opponent kind.
    pub fn with_opponents(opponents: Opponents) -> Self {
        Self::new(PhysicsConfig::new(opponents)).expect("default config is valid")
    }

    /// The configuration.
    pub fn config(&self) -> &PhysicsConfig {
        &self.cfg
    }

    fn pose(&self, h: RigidBodyHandle) -> (f64, f64, f64) {
        let b = &self.world.bodies[h];
        let t = b.translation();
        (t.x as f64, t.y as f64, b.rotation().angle() as f64)
    }

    /// Poses of the robots and the ball.
    pub fn snapshot(&self) -> Snapshot {
        let bt = self.world.bodies[self.h.ball].translation();
        Snapshot {
            robots: [
                self.pose(self.h.robots[0]),
                self.pose(self.h.robots[1]),
                self.pose(self.h.robots[2]),
            ],
            ball: (bt.x as f64, bt.y as f64),
            held: self.held,
        }
    }

    /// Place the learner and the ball (in a fresh world, before the episode).
    pub fn place(&mut self, learner: (f64, f64, f64), ball: (f64, f64)) {
        let b = &mut self.world.bodies[self.h.robots[0]];
        b.set_position(Pose::new(v2(learner.0, learner.1), learner.2 as f32), true);
        let b = &mut self.world.bodies[self.h.ball];
        b.set_translation(v2(ball.0, ball.1), true);
    }

    /// Whether the free ball touches the learner's dribbler zone (a box
    /// `DRIBBLER.0` wide reaching `DRIBBLER.1` in front of the face),
    /// tested with a parry2d shape query.
    pub fn ball_in_dribbler(&self) -> bool {
        let body = &self.world.bodies[self.h.robots[0]];
        let zone = Cuboid::new(Vector::new((DRIBBLER.1 / 2.0) as f32, (DRIBBLER.0 / 2.0) as f32));
        let offset = Pose::from_translation(v2(ROBOT_HALF + DRIBBLER.1 / 2.0, 0.0));
        let zone_pose = *body.position() * offset;
        let ball_pose = *self.world.bodies[self.h.ball].position();
        parry2d::query::intersection_test(&zone_pose, &zone, &ball_pose, &BallShape::new(BALL_RADIUS as f32))
            .map(|i| i.intersecting)
            .unwrap_or(false)
    }

    /// Where a held ball sits: in the dribbler zone, touching the face.
    fn dribbler_point(&self) -> (Vector, Vector) {
        let body = &self.world.bodies[self.h.robots[0]];
        let rot = *body.rotation();
        let p = body
            .position()
            .transform_point(v2(ROBOT_HALF + BALL_RADIUS + 0.002, 0.0));
        (p, rot.transform_vector(Vector::new(1.0, 0.0)))
    }

    fn release(&mut self, extra: f64) {
        self.held = false;
        let (_, fwd) = self.dribbler_point();
        let lv = self.world.bodies[self.h.robots[0]].linvel();
        let b = &mut self.world.bodies[self.h.ball];
        b.set_linvel(lv + fwd * extra as f32, true);
    }

    /// Whether collider `c` touches a wall or another robot (not the ball,
    /// not the learner itself).
    fn touches_obstacle(&self, c: ColliderHandle) -> bool {
        self.world.narrow_phase.contact_pairs_with(c).any(|p| {
            let other = if p.collider1 == c { p.collider2 } else { p.collider1 };
            other != self.h.ball_collider && other != self.h.robot_colliders[0] && p.has_any_active_contact()
        })
    }

    /// Drive one robot from its commanded wheels for one physics step.
    fn drive(&mut self, i: usize) {
        let dt = self.cfg.physics_dt;
        let target = Wheels::new(
            self.targets[i].left * self.noise[i],
            self.targets[i].right * self.noise[i],
        );
        self.wheels[i] = self.cfg.drive.step_toward(self.wheels[i], target, dt);
        let b = &mut self.world.bodies[self.h.robots[i]];
        if b.locked_axes().contains(LockedAxes::TRANSLATION_LOCKED) {
            return;
        }
        let th = b.rotation().angle() as f64;
        let (vx, vy, w) = self.cfg.drive.world_velocity(th, self.wheels[i]);
        // The body never slides sideways; contacts are left to the physics.
        b.set_linvel(v2(vx, vy), true);
        if !b.is_rotation_locked() {
            b.set_angvel(w as f32, true);
        }
    }

    fn gaussian(rng: &mut Rng) -> f64 {
        // Box-Muller.
        let u1: f64 = 1.0 - rng.random::<f64>();
        let u2: f64 = rng.random::<f64>();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }

    fn observe(&self, rng: &mut Rng, obs: &mut Vec<f64>) {
        let s = self.snapshot();
        let pn = self.cfg.position_noise;
        let an = self.cfg.angle_noise;
        let mut n = |sd: f64| if sd > 0.0 { sd * Self::gaussian(rng) } else { 0.0 };
        let (lx, ly, lh) = s.robots[0];
        if self.cfg.obs != ObsGroups::Egocentric {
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
        if self.cfg.obs != ObsGroups::Absolute {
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
        if self.cfg.odometry {
            let w = self.wheels[0];
            if self.cfg.twist {
                let (v, spin) = self.cfg.drive.twist(w);
                obs.push(v);
                obs.push(spin);
            } else {
                obs.push(w.left);
                obs.push(w.right);
            }
        }
    }

    /// A goal at the ball's centre: +1 left pocket, -1 right pocket, by at
    /// least one ball radius past the goal line.
    fn goal(&self) -> Option<f64> {
        let t = self.world.bodies[self.h.ball].translation();
        let (x, y) = (t.x as f64, t.y as f64);
        if y.abs() <= GOAL_HALF_WIDTH {
            if x < -(HALF_LENGTH + BALL_RADIUS) {
                return Some(1.0);
            }
            if x > HALF_LENGTH + BALL_RADIUS {
                return Some(-1.0);
            }
        }
        None
    }

    /// Draw a start: opponents at home at rest, learner at a uniform
    /// position at least 0.10 m from the walls with a uniform heading, ball
    /// at rest at a uniform position at least 0.05 m from the walls; nothing
    /// overlaps a robot.
    fn draw_start(&self, rng: &mut Rng) -> ((f64, f64, f64), (f64, f64)) {
        let homes = self.cfg.homes;
        let clear = |x: f64, y: f64, r: f64, others: &[(f64, f64)]| others.iter().all(|o| (x - o.0).hypot(y - o.1) > r);
        let robot_r = ROBOT_HALF * std::f64::consts::SQRT_2;
        loop {
            let lx = rng.random_range(-(HALF_LENGTH - 0.1)..(HALF_LENGTH - 0.1));
            let ly = rng.random_range(-(HALF_WIDTH - 0.1)..(HALF_WIDTH - 0.1));
            let lh = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
            if !clear(lx, ly, 2.0 * robot_r, &homes) {
                continue;
            }
            let bx = rng.random_range(-(HALF_LENGTH - 0.05)..(HALF_LENGTH - 0.05));
            let by = rng.random_range(-(HALF_WIDTH - 0.05)..(HALF_WIDTH - 0.05));
            if clear(bx, by, robot_r + BALL_RADIUS, &[homes[0], homes[1], (lx, ly)]) {
                return ((lx, ly, lh), (bx, by));
            }
        }
    }
}

impl Env for PhysicsFootball {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    fn reset(&mut self, rng: &mut Rng, obs: &mut Vec<f64>) {
        // A fresh world from the pristine snapshot (never a used world
        // teleported back), then the start poses.
        self.world = self.pristine.clone();
        self.pipeline = PhysicsPipeline::new();
        self.wheels = [Wheels::default(); 3];
        self.targets = [Wheels::default(); 3];
        self.noise = [1.0; 3];
        self.held = false;
        self.steps = 0;
        let (l, b) = self.draw_start(rng);
        self.place(l, b);
        self.observe(rng, obs);
    }

    fn step(&mut self, action: usize, rng: &mut Rng, obs: &mut Vec<f64>) -> Step {
        self.targets[0] = action_targets(action);
        if action == 5 && self.held {
            self.release(self.cfg.kick_speed);
        }
        let kind = self.cfg.opponents;
        for i in 1..3 {
            let choice = match kind {
                Opponents::Static => None,
                Opponents::Offender => Some(rng.random_range(0..2usize)),
                Opponents::Midfielder => Some(rng.random_range(0..4usize)),
            };
            self.targets[i] = choice.map(action_targets).unwrap_or_default();
        }
        if self.cfg.wheel_noise > 0.0 {
            for i in 0..3 {
                self.noise[i] = 1.0 + self.cfg.wheel_noise * Self::gaussian(rng);
            }
        }
        let mut goal = None;
        for _ in 0..self.cfg.substeps {
            // The dribbler catches for the whole Grab step: a ball in the
            // zone, or one that rolls (or is driven) into it, becomes held.
            if action == 4 && !self.held && self.ball_in_dribbler() {
                self.held = true;
            }
            for i in 0..3 {
                self.drive(i);
            }
            if self.held {
                let (p, _) = self.dribbler_point();
                let lv = self.world.bodies[self.h.robots[0]].linvel();
                let b = &mut self.world.bodies[self.h.ball];
                b.set_translation(p, true);
                b.set_linvel(lv, true);
            }
            let w = &mut self.world;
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
            if self.held
                && (self.touches_obstacle(self.h.robot_colliders[0]) || self.touches_obstacle(self.h.ball_collider))
            {
                // The grid's "ball falls down".
                self.release(0.0);
            }
            if let Some(g) = self.goal() {
                goal = Some(g);
                break;
            }
        }
        self.steps += 1;
        self.observe(rng, obs);
        match goal {
            // The learner scored (an own goal ends the episode with r < 0).
            Some(r) if r > 0.0 => Step::success(r),
            Some(r) => Step::terminated(r),
            None => Step {
                reward: -0.01,
                status: if self.steps >= self.cfg.max_steps {
                    Status::Truncated
                } else {
                    Status::Running
                },
                success: false,
            },
        }
    }
}

/// A shaping potential for the physics football (see [`utree::learn::shaping`]):
/// `phi(s) = -(w_ball * |learner - ball| + w_goal * |ball - left goal|)`,
/// distances in metres. It pulls the learner to the ball and the ball to
/// the goal; being potential-based, it leaves the task's optimal policies
/// unchanged. Reads the egocentric features when the spec has them (the
/// ball-to-goal distance by the law of cosines), else the absolute ones.
pub fn approach_potential(spec: &EnvSpec, w_ball: f64, w_goal: f64) -> Result<utree::learn::shaping::Potential> {
    let ix = |n: &str| spec.feature_index(n);
    if let (Some(bd), Some(bb), Some(gd), Some(gb)) =
        (ix("ball_dist"), ix("ball_bearing"), ix("goal_dist"), ix("goal_bearing"))
    {
        return Ok(utree::learn::shaping::Potential::new(move |o: &[f64]| {
            let (db, dg) = (o[bd], o[gd]);
            let d_bg = (db * db + dg * dg - 2.0 * db * dg * (o[bb] - o[gb]).cos())
                .max(0.0)
                .sqrt();
            -(w_ball * db + w_goal * d_bg)
        }));
    }
    if let (Some(lx), Some(ly), Some(bx), Some(by)) = (ix("learner_x"), ix("learner_y"), ix("ball_x"), ix("ball_y")) {
        return Ok(utree::learn::shaping::Potential::new(move |o: &[f64]| {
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

/// Play `episodes` episodes of `cfg` with a frozen policy (nothing is
/// learned), taking a uniformly random action with probability `epsilon` at
/// every step (drawn from `act_rng`; 0 = the greedy policy alone): returns
/// the goals, the own goals and the control steps taken. The starts come
/// from `rng` alone, so policies played from equal `rng`s meet the same
/// starts.
pub fn play_frozen<A: utree::train::Agent + ?Sized>(
    cfg: PhysicsConfig,
    agent: &A,
    episodes: usize,
    epsilon: f64,
    rng: &mut Rng,
    act_rng: &mut Rng,
) -> Result<(usize, usize, usize)> {
    let mut env = PhysicsFootball::new(cfg)?;
    let mut buf = utree::train::Buffers::default();
    let (mut goals, mut own, mut steps) = (0, 0, 0);
    for _ in 0..episodes {
        let st = utree::train::run_frozen_episode(&mut env, agent, epsilon, rng, act_rng, &mut buf, u32::MAX)?;
        steps += st.length as usize;
        if st.status == Status::Terminated {
            if st.last_reward > 0.0 {
                goals += 1;
            } else {
                own += 1;
            }
        }
    }
    Ok((goals, own, steps))
}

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

    /// The action for an observation.
    pub fn act(&self, o: &[f64]) -> usize {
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

/// The controller as an [`Agent`](utree::train::Agent) that acts and never
/// learns, so the training and evaluation loops can run it.
impl utree::train::Agent for ReflexController {
    fn begin_episode(&mut self, obs: &[f64], _rng: &mut Rng) -> usize {
        self.act(obs)
    }
    fn observe(&mut self, _obs: &[f64], _action: usize, _step: Step, next_obs: &[f64], _rng: &mut Rng) -> usize {
        self.act(next_obs)
    }
    fn end_episode(&mut self, _rng: &mut Rng) -> Result<()> {
        Ok(())
    }
    fn greedy_action(&self, obs: &[f64]) -> usize {
        self.act(obs)
    }
    fn size(&self) -> usize {
        0
    }
    fn epsilon(&self) -> f64 {
        0.0
    }
}
