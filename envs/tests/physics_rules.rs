//! Rules of docs/rules/physics-football.md: field, goals, dribbler,
//! kick, ball falls, opponents, truncation, observation, determinism.

use utree::env::{Env, Status};
use utree::rng::rng_from_seed;
use utree_envs::grid::Opponents;
use utree_envs::physics::{ObsGroups, PhysicsConfig, PhysicsFootball, BALL_RADIUS, HALF_LENGTH, ROBOT_HALF};

const FORWARD: usize = 0;
const BACKWARD: usize = 1;
const TURN_LEFT: usize = 2;
const GRAB: usize = 4;
const KICK: usize = 5;

fn fresh(kind: Opponents) -> (PhysicsFootball, utree::Rng, Vec<f64>) {
    let mut env = PhysicsFootball::with_opponents(kind);
    let mut rng = rng_from_seed(1);
    let mut obs = Vec::new();
    env.reset(&mut rng, &mut obs);
    (env, rng, obs)
}

fn step(env: &mut PhysicsFootball, a: usize, rng: &mut utree::Rng) -> utree::env::Step {
    let mut obs = Vec::new();
    let s = env.step(a, rng, &mut obs);
    env.spec().check_observation(&obs).unwrap();
    s
}

#[test]
fn observation_groups_have_the_spec_features() {
    for (g, n) in [
        (ObsGroups::Absolute, 10),
        (ObsGroups::Egocentric, 6),
        (ObsGroups::Both, 16),
    ] {
        let env = PhysicsFootball::new(PhysicsConfig::new(Opponents::Static).obs(g)).unwrap();
        assert_eq!(env.spec().n_features(), n);
        assert_eq!(env.spec().n_actions(), 6);
    }
    let (env, _, obs) = fresh(Opponents::Static);
    assert_eq!(obs.len(), 16);
    env.spec().check_observation(&obs).unwrap();
    let names: Vec<&str> = env.spec().features.iter().map(|f| f.name.as_str()).collect();
    assert_eq!(
        &names[..6],
        [
            "learner_x",
            "learner_y",
            "learner_heading",
            "ball_x",
            "ball_y",
            "ball_held"
        ]
    );
    assert!(env.spec().features[5].is_discrete());
}

#[test]
fn start_distribution_respects_the_clearances() {
    let mut env = PhysicsFootball::with_opponents(Opponents::Midfielder);
    let mut rng = rng_from_seed(3);
    let mut obs = Vec::new();
    for _ in 0..300 {
        obs.clear();
        env.reset(&mut rng, &mut obs);
        let s = env.snapshot();
        let (lx, ly, _) = s.robots[0];
        assert!(lx.abs() <= HALF_LENGTH - 0.1 && ly.abs() <= 0.65 - 0.1);
        assert!(s.ball.0.abs() <= HALF_LENGTH - 0.05 && s.ball.1.abs() <= 0.65 - 0.05);
        assert_eq!(s.robots[1], (-0.214f32 as f64, -0.26f32 as f64, 0.0));
        for r in &s.robots[1..] {
            assert!((lx - r.0).hypot(ly - r.1) > 2.0 * ROBOT_HALF);
            assert!((s.ball.0 - r.0).hypot(s.ball.1 - r.1) > ROBOT_HALF + BALL_RADIUS);
        }
        assert!(!s.held);
    }
}

#[test]
fn driving_forward_follows_the_heading() {
    let (mut env, mut rng, _) = fresh(Opponents::Static);
    env.place((0.3, -0.3, 0.5), (-0.5, 0.5));
    for _ in 0..5 {
        step(&mut env, FORWARD, &mut rng);
    }
    let (x, y, th) = env.snapshot().robots[0];
    let d = (x - 0.3).hypot(y + 0.3);
    assert!(d > 0.1 && d < 0.4, "moved {d}");
    assert!(((y + 0.3).atan2(x - 0.3) - 0.5).abs() < 0.02, "no sideways slip");
    assert!((th - 0.5).abs() < 1e-3);
    // Turning in place changes the heading, not the position.
    let before = env.snapshot().robots[0];
    for _ in 0..3 {
        step(&mut env, TURN_LEFT, &mut rng);
    }
    let after = env.snapshot().robots[0];
    assert!(after.2 > before.2 + 0.1);
}

#[test]
fn grab_holds_the_ball_and_kick_releases_it_forward() {
    let (mut env, mut rng, _) = fresh(Opponents::Static);
    // Ball just in front of the face of a learner heading +x.
    env.place((0.2, -0.3, 0.0), (0.2 + ROBOT_HALF + 0.015, -0.3));
    assert!(env.ball_in_dribbler());
    step(&mut env, GRAB, &mut rng);
    assert!(env.snapshot().held);
    for _ in 0..4 {
        step(&mut env, BACKWARD, &mut rng);
    }
    let s = env.snapshot();
    assert!(s.held, "a held ball follows the robot");
    assert!((s.ball.0 - (s.robots[0].0 + ROBOT_HALF + BALL_RADIUS)).abs() < 0.01);
    step(&mut env, KICK, &mut rng);
    assert!(!env.snapshot().held);
    let x0 = env.snapshot().ball.0;
    step(&mut env, GRAB, &mut rng);
    assert!(env.snapshot().ball.0 > x0 + 0.05, "kicked along the heading");
    // A ball out of reach cannot be grabbed.
    env.place((0.2, -0.3, 0.0), (-0.4, 0.4));
    assert!(!env.ball_in_dribbler());
}

#[test]
fn grab_catches_a_ball_that_enters_the_zone_during_the_step() {
    let gap = |env: &PhysicsFootball| {
        let s = env.snapshot();
        s.ball.0 - s.robots[0].0 - ROBOT_HALF - BALL_RADIUS
    };
    // Heading +x toward a ball on the x axis; three Forward steps cover
    // about 0.09 m and leave the robot at ~0.6 m/s, ~0.06 m short of the
    // ball: out of the zone (reach 0.03 m) when the Grab step starts; the
    // step brakes over ~0.05 m and the ball touches the zone on the way.
    let (mut env, mut rng, _) = fresh(Opponents::Static);
    env.place((0.0, 0.0, 0.0), (0.215, 0.0));
    for _ in 0..3 {
        step(&mut env, FORWARD, &mut rng);
    }
    let g = gap(&env);
    assert!(g > 0.04 && g < 0.08, "gap {g}");
    assert!(!env.ball_in_dribbler());
    step(&mut env, GRAB, &mut rng);
    assert!(env.snapshot().held, "the Grab step catches the ball it rolls onto");
    // A Forward step along the same path pushes the ball instead.
    let (mut env, mut rng, _) = fresh(Opponents::Static);
    env.place((0.0, 0.0, 0.0), (0.215, 0.0));
    for _ in 0..4 {
        step(&mut env, FORWARD, &mut rng);
    }
    assert!(!env.snapshot().held);
    // At rest, a Grab step catches nothing out of reach.
    let (mut env, mut rng, _) = fresh(Opponents::Static);
    env.place((0.0, 0.0, 0.0), (ROBOT_HALF + BALL_RADIUS + 0.05, 0.0));
    step(&mut env, GRAB, &mut rng);
    assert!(!env.snapshot().held);
}

#[test]
fn a_held_ball_falls_when_the_learner_hits_a_wall() {
    let (mut env, mut rng, _) = fresh(Opponents::Static);
    env.place((0.0, 0.5, std::f64::consts::FRAC_PI_2), (0.0, 0.5 + ROBOT_HALF + 0.015));
    step(&mut env, GRAB, &mut rng);
    assert!(env.snapshot().held);
    let mut dropped = false;
    for _ in 0..20 {
        step(&mut env, FORWARD, &mut rng);
        if !env.snapshot().held {
            dropped = true;
            break;
        }
    }
    assert!(dropped, "driving into the top wall drops the ball");
}

#[test]
fn goals_score_plus_one_left_and_minus_one_right() {
    for (x, dir, reward) in [(-0.55, std::f64::consts::PI, 1.0), (0.55, 0.0, -1.0)] {
        let (mut env, mut rng, _) = fresh(Opponents::Static);
        let fx = x + dir.cos() * (ROBOT_HALF + 0.015);
        env.place((x, 0.0, dir), (fx, 0.0));
        step(&mut env, GRAB, &mut rng);
        step(&mut env, KICK, &mut rng);
        let mut end = None;
        for _ in 0..30 {
            let s = step(&mut env, GRAB, &mut rng);
            if s.status == Status::Terminated {
                end = Some(s.reward);
                break;
            }
        }
        assert_eq!(end, Some(reward), "kick toward x = {x}");
    }
}

#[test]
fn episodes_are_truncated_after_600_control_steps() {
    let (mut env, mut rng, _) = fresh(Opponents::Offender);
    env.place((0.5, 0.5, 0.0), (-0.6, -0.6));
    for t in 1..=600 {
        let s = step(&mut env, TURN_LEFT, &mut rng);
        assert_eq!(s.reward, -0.01);
        let expect = if t < 600 { Status::Running } else { Status::Truncated };
        assert_eq!(s.status, expect, "step {t}");
    }
}

#[test]
fn offenders_walk_their_rows_and_midfielders_turn() {
    let (mut env, mut rng, _) = fresh(Opponents::Offender);
    env.place((0.5, 0.5, 0.0), (0.6, -0.6));
    let mut xs = Vec::new();
    for _ in 0..200 {
        step(&mut env, TURN_LEFT, &mut rng);
        let s = env.snapshot();
        xs.push(s.robots[1].0);
        assert!((s.robots[1].1 + 0.26).abs() < 0.01, "offender stays on its row");
        assert!(s.robots[1].2.abs() < 1e-6, "rotation locked, heading +x");
    }
    let spread =
        xs.iter().cloned().fold(f64::NEG_INFINITY, f64::max) - xs.iter().cloned().fold(f64::INFINITY, f64::min);
    assert!(spread > 0.05, "random walk along the row: {spread}");
    let (mut env, mut rng, _) = fresh(Opponents::Midfielder);
    env.place((0.5, 0.5, 0.0), (0.6, -0.6));
    for _ in 0..100 {
        step(&mut env, TURN_LEFT, &mut rng);
    }
    let s = env.snapshot();
    assert!(
        s.robots[1].2.abs() > 1e-3 || s.robots[2].2.abs() > 1e-3,
        "midfielders turn"
    );
    let (mut env, mut rng, _) = fresh(Opponents::Static);
    for _ in 0..50 {
        step(&mut env, TURN_LEFT, &mut rng);
    }
    assert_eq!(env.snapshot().robots[1].0, -0.214f32 as f64);
}

fn trajectory(env: &mut PhysicsFootball, seed: u64, steps: usize) -> Vec<f64> {
    let mut rng = rng_from_seed(seed);
    let mut arng = rng_from_seed(seed ^ 77);
    let mut obs = Vec::new();
    let mut all = Vec::new();
    env.reset(&mut rng, &mut obs);
    for t in 0..steps {
        obs.clear();
        let a = (utree::rng::splitmix64(t as u64 ^ (arng_next(&mut arng))) % 6) as usize;
        let s = env.step(a, &mut rng, &mut obs);
        all.extend_from_slice(&obs);
        all.push(s.reward);
        if s.status.is_done() {
            obs.clear();
            env.reset(&mut rng, &mut obs);
            all.extend_from_slice(&obs);
        }
    }
    all
}

fn arng_next(r: &mut utree::Rng) -> u64 {
    use rand::Rng as _;
    r.next_u64()
}

#[test]
fn same_seed_same_trajectory_and_reset_equals_fresh() {
    let mut a = PhysicsFootball::with_opponents(Opponents::Midfielder);
    let mut b = PhysicsFootball::with_opponents(Opponents::Midfielder);
    let ta = trajectory(&mut a, 5, 3000);
    let tb = trajectory(&mut b, 5, 3000);
    assert!(ta.iter().zip(&tb).all(|(x, y)| x.to_bits() == y.to_bits()));
    // The used world `a`, reset, behaves exactly like the fresh world `c`.
    let mut c = PhysicsFootball::with_opponents(Opponents::Midfielder);
    let ta2 = trajectory(&mut a, 9, 3000);
    let tc = trajectory(&mut c, 9, 3000);
    assert_eq!(ta2.len(), tc.len());
    assert!(ta2.iter().zip(&tc).all(|(x, y)| x.to_bits() == y.to_bits()));
    assert_ne!(ta, ta2);
}

#[test]
fn bad_configs_are_rejected() {
    let mut c = PhysicsConfig::new(Opponents::Static);
    c.substeps = 0;
    assert!(PhysicsFootball::new(c).unwrap_err().to_string().contains("substeps"));
    let mut c = PhysicsConfig::new(Opponents::Static);
    c.homes[0] = (0.9, 0.0);
    assert!(PhysicsFootball::new(c).unwrap_err().to_string().contains("homes"));
    assert!(ObsGroups::parse("polar").is_err());
}

#[test]
fn noise_perturbs_observations_deterministically() {
    let mut c = PhysicsConfig::new(Opponents::Static);
    c.position_noise = 0.01;
    c.angle_noise = 0.02;
    c.wheel_noise = 0.1;
    let mut a = PhysicsFootball::new(c).unwrap();
    let mut b = PhysicsFootball::new(c).unwrap();
    let mut quiet = PhysicsFootball::with_opponents(Opponents::Static);
    let ta = trajectory(&mut a, 2, 200);
    assert_eq!(ta, trajectory(&mut b, 2, 200));
    assert_ne!(ta, trajectory(&mut quiet, 2, 200));
}

/// Plays `n` episodes of the reflex controller with exploration rate
/// `epsilon`; returns (goals, own goals).
fn reflex_goals(cfg: PhysicsConfig, n: usize, epsilon: f64) -> (usize, usize) {
    let c = utree_envs::physics::ReflexController::new(&cfg).unwrap();
    let (goals, own, _) = c
        .play(cfg, n, epsilon, &mut rng_from_seed(11), &mut rng_from_seed(12))
        .unwrap();
    (goals, own)
}

#[test]
fn odometry_appends_the_wheel_speeds_and_a_reflex_policy_scores() {
    let cfg = PhysicsConfig::new(Opponents::Static).odometry(true);
    let spec = utree_envs::physics::physics_spec(&cfg);
    assert_eq!(spec.n_features(), 18);
    assert_eq!(spec.features[16].name, "wheel_left");
    let mut env = PhysicsFootball::new(cfg).unwrap();
    let mut rng = rng_from_seed(3);
    let mut obs = Vec::new();
    env.reset(&mut rng, &mut obs);
    assert_eq!(&obs[16..], &[0.0, 0.0], "a fresh robot is at rest");
    for _ in 0..3 {
        obs.clear();
        env.step(FORWARD, &mut rng, &mut obs);
    }
    // 2 m/s^2 for 0.3 s: both wheels at 0.6 m/s.
    assert!(
        (obs[16] - 0.6).abs() < 1e-9 && (obs[17] - 0.6).abs() < 1e-9,
        "{:?}",
        &obs[16..]
    );
    // The task can be scored by a plain memoryless policy (random play
    // scores in about 1% of the episodes).
    let (goals, own) = reflex_goals(PhysicsConfig::new(Opponents::Static), 40, 0.0);
    assert!(
        goals >= 4 && goals > own,
        "reflex controller: {goals} goals, {own} own goals in 40 episodes"
    );
    // With the wheel speeds it predicts its stops; a little exploration
    // breaks the loops a deterministic memoryless policy can fall into.
    let ego = PhysicsConfig::new(Opponents::Static)
        .obs(ObsGroups::Egocentric)
        .odometry(true);
    let (alone, _) = reflex_goals(ego, 40, 0.0);
    let (explored, own) = reflex_goals(ego, 40, 0.1);
    eprintln!("reflex with odometry: {alone} / 40 goals alone, {explored} / 40 with epsilon 0.1 ({own} own)");
    assert!(
        explored >= 28 && explored > alone,
        "{explored} goals with epsilon 0.1, {alone} without"
    );
}

#[test]
fn static_opponents_do_not_move_even_when_pushed() {
    let (mut env, mut rng, _) = fresh(Opponents::Static);
    // Face O1 (home (-0.214, -0.26)) from 0.15 m to its right and push.
    env.place((-0.064, -0.26, std::f64::consts::PI), (0.5, 0.5));
    let home = env.snapshot().robots[1];
    for _ in 0..30 {
        step(&mut env, FORWARD, &mut rng);
    }
    let s = env.snapshot();
    assert_eq!(
        (s.robots[1].0, s.robots[1].1),
        (home.0, home.1),
        "a static opponent moved"
    );
    // The learner was stopped by it.
    assert!(s.robots[0].0 > -0.214 + 2.0 * ROBOT_HALF - 0.01, "{:?}", s.robots[0]);
}

#[test]
fn twist_odometry_is_the_body_twist_of_the_wheel_speeds() {
    let wheels_cfg = PhysicsConfig::new(Opponents::Static).odometry(true);
    let twist_cfg = PhysicsConfig::new(Opponents::Static).twist_odometry();
    let spec = utree_envs::physics::physics_spec(&twist_cfg);
    assert_eq!(spec.features[16].name, "speed");
    assert_eq!(spec.features[17].name, "spin");
    let drive = twist_cfg.drive;
    let (mut a, mut b) = (
        PhysicsFootball::new(wheels_cfg).unwrap(),
        PhysicsFootball::new(twist_cfg).unwrap(),
    );
    let (mut ra, mut rb) = (rng_from_seed(5), rng_from_seed(5));
    let (mut oa, mut ob) = (Vec::new(), Vec::new());
    a.reset(&mut ra, &mut oa);
    b.reset(&mut rb, &mut ob);
    for (t, act) in [FORWARD, FORWARD, TURN_LEFT, TURN_LEFT, GRAB, BACKWARD, TURN_LEFT]
        .into_iter()
        .enumerate()
    {
        oa.clear();
        ob.clear();
        a.step(act, &mut ra, &mut oa);
        b.step(act, &mut rb, &mut ob);
        b.spec().check_observation(&ob).unwrap();
        // Same world, same features but the last two.
        assert_eq!(oa[..16], ob[..16], "step {t}");
        let (v, w) = drive.twist(utree_envs::diff_drive::Wheels::new(oa[16], oa[17]));
        assert_eq!((ob[16], ob[17]), (v, w), "step {t}");
    }
    // Three TurnLeft steps from rest: wheels at (-0.4, 0.4), a spin in place
    // at 0.8 / 0.075 = 10.7 rad/s.
    let mut c = PhysicsFootball::new(twist_cfg).unwrap();
    let mut r = rng_from_seed(5);
    let mut o = Vec::new();
    c.reset(&mut r, &mut o);
    for _ in 0..3 {
        o.clear();
        c.step(TURN_LEFT, &mut r, &mut o);
    }
    assert!(o[16].abs() < 1e-9 && o[17] > 10.0, "spin in place: {:?}", &o[16..]);
}
