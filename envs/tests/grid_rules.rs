//! One test per rule of docs/rules/grid-football.md.

use utree::env::{Env, Status};
use utree::rng::rng_from_seed;
use utree_envs::grid::{Action, Cell, GridConfig, GridFootball, GridState, Opponents, STEP_REWARD};

fn st(l: (i8, i8), b: (i8, i8), picked: bool, o1: (i8, i8), o2: (i8, i8)) -> GridState {
    GridState {
        learner: Cell::new(l.0, l.1),
        ball: Cell::new(b.0, b.1),
        picked,
        opp: [Cell::new(o1.0, o1.1), Cell::new(o2.0, o2.1)],
    }
}

const HOMES: ((i8, i8), (i8, i8)) = ((3, 2), (3, 4));

fn learner_only(s: GridState, a: Action) -> (GridState, Option<f64>) {
    let mut s = s;
    let r = s.apply_learner(a);
    (s, r)
}

#[test]
fn field_has_35_cells_and_goals_are_outside() {
    let cells: Vec<Cell> = (0..35).map(Cell::from_index).collect();
    assert!(cells.iter().all(|c| c.on_field()));
    assert_eq!(cells.iter().collect::<std::collections::HashSet<_>>().len(), 35);
    assert!(!Cell::new(0, 3).on_field());
    assert!(!Cell::new(8, 3).on_field());
    for (i, c) in cells.iter().enumerate() {
        assert_eq!(c.index(), i);
    }
}

#[test]
fn moves_follow_the_axes() {
    let s = st((4, 3), (1, 1), false, (6, 5), (6, 1));
    assert_eq!(learner_only(s, Action::Left).0.learner, Cell::new(3, 3));
    assert_eq!(learner_only(s, Action::Right).0.learner, Cell::new(5, 3));
    assert_eq!(learner_only(s, Action::Up).0.learner, Cell::new(4, 4));
    assert_eq!(learner_only(s, Action::Down).0.learner, Cell::new(4, 2));
}

#[test]
fn moves_off_the_field_are_ignored() {
    for (l, a) in [
        ((1, 1), Action::Left),
        ((7, 2), Action::Right),
        ((2, 5), Action::Up),
        ((2, 1), Action::Down),
    ] {
        let s = st(l, (4, 4), false, (6, 5), (6, 1));
        let (n, r) = learner_only(s, a);
        assert_eq!(n, s, "{a:?} from {l:?}");
        assert_eq!(r, None);
    }
}

#[test]
fn goal_cells_are_outside_without_the_ball() {
    let s = st((1, 3), (4, 4), false, (6, 5), (6, 1));
    assert_eq!(learner_only(s, Action::Left), (s, None));
    let s = st((7, 3), (4, 4), false, (6, 5), (6, 1));
    assert_eq!(learner_only(s, Action::Right), (s, None));
}

#[test]
fn moves_into_an_opponent_are_ignored() {
    let s = st((2, 2), (5, 5), false, (3, 2), (3, 4));
    assert_eq!(learner_only(s, Action::Right), (s, None));
}

#[test]
fn carried_ball_moves_with_the_learner() {
    let s = st((4, 3), (4, 3), true, (6, 5), (6, 1));
    let (n, _) = learner_only(s, Action::Up);
    assert_eq!(n.learner, Cell::new(4, 4));
    assert_eq!(n.ball, Cell::new(4, 4));
    assert!(n.picked);
}

#[test]
fn carried_ball_falls_when_blocked_by_a_wall_or_opponent() {
    // Wall.
    let s = st((4, 5), (4, 5), true, (6, 5), (6, 1));
    let (n, r) = learner_only(s, Action::Up);
    assert_eq!(r, None);
    assert_eq!((n.learner, n.ball, n.picked), (Cell::new(4, 5), Cell::new(4, 5), false));
    // Opponent.
    let s = st((2, 2), (2, 2), true, (3, 2), (3, 4));
    let (n, _) = learner_only(s, Action::Right);
    assert_eq!((n.learner, n.ball, n.picked), (Cell::new(2, 2), Cell::new(2, 2), false));
    // A goal cell approached from a wrong row is a wall: (1, 2) -> (0, 2).
    let s = st((1, 2), (1, 2), true, (3, 2), (3, 4));
    let (n, r) = learner_only(s, Action::Left);
    assert_eq!(r, None);
    assert!(!n.picked);
}

#[test]
fn pick_and_put() {
    let s = st((4, 3), (4, 3), false, (6, 5), (6, 1));
    let (n, _) = learner_only(s, Action::Pick);
    assert!(n.picked);
    let (m, _) = learner_only(n, Action::Put);
    assert!(!m.picked);
    assert_eq!(m.ball, Cell::new(4, 3));
    // Pick with the ball elsewhere: nothing.
    let s = st((4, 3), (5, 3), false, (6, 5), (6, 1));
    assert_eq!(learner_only(s, Action::Pick), (s, None));
    // Put without the ball: nothing.
    assert_eq!(learner_only(s, Action::Put), (s, None));
    // Pick while carrying: nothing.
    let s = st((4, 3), (4, 3), true, (6, 5), (6, 1));
    assert_eq!(learner_only(s, Action::Pick), (s, None));
}

#[test]
fn goals_end_the_episode_with_plus_or_minus_one() {
    let s = st((1, 3), (1, 3), true, (3, 2), (3, 4));
    let o = s.apply(Action::Left, Opponents::Midfielder, 0, 0);
    assert!(o.terminal);
    assert_eq!(o.reward, 1.0);
    let s = st((7, 3), (7, 3), true, (3, 2), (3, 4));
    let o = s.apply(Action::Right, Opponents::Midfielder, 0, 0);
    assert!(o.terminal);
    assert_eq!(o.reward, -1.0);
    // Through the env: status Terminated, the goal step carries only +1.
    let mut env = GridFootball::with_opponents(Opponents::Static);
    env.set_state(st((1, 3), (1, 3), true, (3, 2), (3, 4)));
    let mut rng = rng_from_seed(1);
    let mut obs = Vec::new();
    let step = env.step(Action::Left as usize, &mut rng, &mut obs);
    assert_eq!(step.status, Status::Terminated);
    assert_eq!(step.reward, 1.0);
}

#[test]
fn every_other_step_costs_a_hundredth() {
    let mut env = GridFootball::with_opponents(Opponents::Midfielder);
    let mut rng = rng_from_seed(3);
    let mut obs = Vec::new();
    env.reset(&mut rng, &mut obs);
    for _ in 0..50 {
        obs.clear();
        let s = env.step(Action::Up as usize, &mut rng, &mut obs);
        assert_eq!(s.reward, STEP_REWARD);
        assert_eq!(s.status, Status::Running);
    }
}

#[test]
fn opponents_resolve_o1_first_against_o2_start_cell() {
    // O1 at (3,2) wants Right into O2's start cell (4,2): blocked, even though
    // O2 leaves it this step.
    let mut s = st((7, 5), (7, 5), false, (3, 2), (4, 2));
    s.apply_opponents(Opponents::Offender, 1, 1);
    assert_eq!(s.opp, [Cell::new(3, 2), Cell::new(5, 2)]);
    // O2 may step into the cell O1 just left.
    let mut s = st((7, 5), (7, 5), false, (3, 2), (4, 2));
    s.apply_opponents(Opponents::Offender, 0, 0);
    assert_eq!(s.opp, [Cell::new(2, 2), Cell::new(3, 2)]);
    // O2 is checked against O1 after O1 moved: both want (4, 3).
    let mut s = st((7, 5), (7, 5), false, (3, 3), (5, 3));
    s.apply_opponents(Opponents::Midfielder, 1, 0);
    assert_eq!(s.opp, [Cell::new(4, 3), Cell::new(5, 3)]);
}

#[test]
fn opponents_avoid_the_learner_after_its_move_and_the_walls() {
    // The learner moves into (3, 3); O1 at (3, 2) wants Up into it.
    let s = st((2, 3), (6, 6 - 1), false, (3, 2), (6, 1));
    let o = s.apply(Action::Right, Opponents::Midfielder, 2, 3);
    assert_eq!(o.state.learner, Cell::new(3, 3));
    assert_eq!(o.state.opp[0], Cell::new(3, 2));
    // O2 at (6, 1) wants Down off the field.
    assert_eq!(o.state.opp[1], Cell::new(6, 1));
    // A cell the learner just left is free.
    let s = st((3, 3), (6, 5), false, (3, 2), (6, 1));
    let o = s.apply(Action::Left, Opponents::Midfielder, 2, 0);
    assert_eq!(o.state.opp[0], Cell::new(3, 3));
}

#[test]
fn opponents_may_stand_on_a_free_ball_and_never_touch_it() {
    let s = st((7, 5), (4, 2), false, (3, 2), (3, 4));
    let o = s.apply(Action::Up, Opponents::Offender, 1, 1);
    assert_eq!(o.state.opp[0], Cell::new(4, 2));
    assert_eq!(o.state.ball, Cell::new(4, 2));
    assert!(!o.state.picked);
}

#[test]
fn static_never_move_offenders_keep_their_rows_midfielders_use_four_moves() {
    for kind in Opponents::ALL {
        let mut env = GridFootball::with_opponents(kind);
        let mut rng = rng_from_seed(11);
        let mut obs = Vec::new();
        env.reset(&mut rng, &mut obs);
        let mut seen = std::collections::HashSet::new();
        let mut moves = [0usize; 4];
        for t in 0..4000 {
            let before = env.state().opp[0];
            obs.clear();
            // The learner parks in a corner, away from the opponents.
            let s = env.step(
                if t % 2 == 0 {
                    Action::Pick as usize
                } else {
                    Action::Put as usize
                },
                &mut rng,
                &mut obs,
            );
            if s.status != Status::Running {
                obs.clear();
                env.reset(&mut rng, &mut obs);
                continue;
            }
            let after = env.state().opp[0];
            seen.insert(after);
            let d = (after.x - before.x, after.y - before.y);
            match d {
                (-1, 0) => moves[0] += 1,
                (1, 0) => moves[1] += 1,
                (0, 1) => moves[2] += 1,
                (0, -1) => moves[3] += 1,
                _ => {}
            }
        }
        match kind {
            Opponents::Static => assert_eq!(seen.len(), 1),
            Opponents::Offender => {
                assert!(seen.iter().all(|c| c.y == 2));
                assert!(
                    moves[0] > 500 && moves[1] > 500 && moves[2] == 0 && moves[3] == 0,
                    "{moves:?}"
                );
            }
            Opponents::Midfielder => {
                assert!(seen.len() > 20);
                assert!(moves.iter().all(|&m| m > 300), "{moves:?}");
            }
        }
    }
}

#[test]
fn opponent_choices_are_uniform() {
    // With room to move in every direction, each of the 4 moves of O1 happens ~1/4 of the time.
    let mut counts = [0usize; 4];
    let mut env = GridFootball::with_opponents(Opponents::Midfielder);
    let mut rng = rng_from_seed(5);
    let mut obs = Vec::new();
    let n = 40_000;
    for _ in 0..n {
        env.set_state(st((7, 5), (7, 5), false, (4, 3), (1, 1)));
        obs.clear();
        env.step(Action::Pick as usize, &mut rng, &mut obs);
        let o = env.state().opp[0];
        let k = match (o.x - 4, o.y - 3) {
            (-1, 0) => 0,
            (1, 0) => 1,
            (0, 1) => 2,
            (0, -1) => 3,
            d => panic!("unexpected move {d:?}"),
        };
        counts[k] += 1;
    }
    for c in counts {
        let p = c as f64 / n as f64;
        assert!((p - 0.25).abs() < 0.01, "{counts:?}");
    }
}

#[test]
fn start_distribution_is_uniform_over_distinct_free_cells() {
    let cfg = GridConfig::new(Opponents::Midfielder);
    let starts = GridFootball::start_states(&cfg);
    assert_eq!(starts.len(), 33 * 32);
    let mut rng = rng_from_seed(9);
    let mut counts = std::collections::HashMap::new();
    let n = 200_000;
    for _ in 0..n {
        let s = GridFootball::sample_start(&cfg, &mut rng);
        assert_ne!(s.learner, s.ball);
        assert!(!s.picked);
        assert_eq!(
            s.opp,
            [Cell::new(HOMES.0 .0, HOMES.0 .1), Cell::new(HOMES.1 .0, HOMES.1 .1)]
        );
        assert!(!s.opp.contains(&s.learner) && !s.opp.contains(&s.ball));
        *counts.entry((s.learner, s.ball)).or_insert(0usize) += 1;
    }
    assert_eq!(counts.len(), 33 * 32);
    let expect = n as f64 / (33.0 * 32.0);
    let chi2: f64 = counts.values().map(|&c| (c as f64 - expect).powi(2) / expect).sum();
    // 1055 degrees of freedom: mean 1055, sd ~46.
    assert!(chi2 < 1055.0 + 6.0 * 46.0, "chi2 {chi2}");
}

#[test]
fn episodes_are_truncated_after_1000_steps() {
    let mut env = GridFootball::with_opponents(Opponents::Offender);
    let mut rng = rng_from_seed(2);
    let mut obs = Vec::new();
    env.reset(&mut rng, &mut obs);
    for t in 1..=1000 {
        obs.clear();
        let s = env.step(Action::Put as usize, &mut rng, &mut obs);
        if t < 1000 {
            assert_eq!(s.status, Status::Running, "step {t}");
        } else {
            assert_eq!(s.status, Status::Truncated);
        }
    }
}

#[test]
fn observation_has_nine_features_and_a_picked_ball_reports_the_learner_cell() {
    let env = GridFootball::with_opponents(Opponents::Midfielder);
    let names: Vec<&str> = env.spec().features.iter().map(|f| f.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "learner_x",
            "learner_y",
            "ball_x",
            "ball_y",
            "ball_picked",
            "o1_x",
            "o1_y",
            "o2_x",
            "o2_y"
        ]
    );
    assert_eq!(env.spec().actions, ["Left", "Right", "Up", "Down", "Pick", "Put"]);
    let mut obs = Vec::new();
    st((2, 4), (2, 4), true, (3, 2), (5, 5)).observe(&mut obs);
    assert_eq!(obs, [2.0, 4.0, 2.0, 4.0, 1.0, 3.0, 2.0, 5.0, 5.0]);
    obs.clear();
    st((2, 4), (6, 1), false, (3, 2), (5, 5)).observe(&mut obs);
    assert_eq!(obs, [2.0, 4.0, 6.0, 1.0, 0.0, 3.0, 2.0, 5.0, 5.0]);
    env.spec().check_observation(&obs).unwrap();
}

#[test]
fn paper_state_counts() {
    assert_eq!(
        GridFootball::with_opponents(Opponents::Static).paper_state_count(),
        2_452
    );
    assert_eq!(
        GridFootball::with_opponents(Opponents::Offender).paper_state_count(),
        120_052
    );
    assert_eq!(
        GridFootball::with_opponents(Opponents::Midfielder).paper_state_count(),
        3_001_252
    );
}

#[test]
fn bad_homes_are_rejected_with_a_message() {
    let e = GridFootball::new(GridConfig::new(Opponents::Static).homes(Cell::new(0, 3), Cell::new(3, 4))).unwrap_err();
    assert!(e.to_string().contains("field cells"), "{e}");
    let e = GridFootball::new(GridConfig::new(Opponents::Static).homes(Cell::new(3, 3), Cell::new(3, 3))).unwrap_err();
    assert!(e.to_string().contains("differ"), "{e}");
    assert!(Opponents::parse("goalie").is_err());
}

#[test]
fn same_seed_same_trajectory() {
    let run = |seed| {
        let mut env = GridFootball::with_opponents(Opponents::Midfielder);
        let mut rng = rng_from_seed(seed);
        let mut obs = Vec::new();
        let mut all = Vec::new();
        env.reset(&mut rng, &mut obs);
        for t in 0..500 {
            obs.clear();
            env.step(t % 6, &mut rng, &mut obs);
            all.extend_from_slice(&obs);
        }
        all
    };
    assert_eq!(run(4), run(4));
    assert_ne!(run(4), run(5));
}

#[test]
fn exact_optimum_static_and_offender() {
    use utree::exact::{Mdp, Rule};
    use utree_envs::grid::GridModel;
    // The exact figures under these rules: reachable states, and the expected
    // moves of the greedy and the epsilon-soft optimum (the midfielder is
    // checked by the `exact` example).
    for (kind, states, greedy, soft) in [
        (Opponents::Static, 1_122, 10.4242, 11.5336),
        (Opponents::Offender, 58_212, 10.5340, 11.6640),
    ] {
        let mdp = Mdp::build(&GridModel::new(GridConfig::new(kind)).unwrap()).unwrap();
        assert_eq!(mdp.n_states(), states);
        let (q, _) = mdp.solve(0.95, 0.0, 1e-12, 10_000);
        let g = mdp.expected_moves(&Rule::Deterministic(mdp.greedy(&q, 1e-9)), 1000);
        assert!((g.moves - greedy).abs() < 5e-5, "{kind}: greedy {}", g.moves);
        let (qe, _) = mdp.solve(0.95, 0.0774, 1e-12, 10_000);
        let e = mdp.expected_moves(
            &Rule::EpsilonGreedy {
                greedy: mdp.greedy(&qe, 1e-9),
                epsilon: 0.0774,
            },
            1000,
        );
        assert!((e.moves - soft).abs() < 5e-5, "{kind}: eps-soft {}", e.moves);
        // A policy that never scores is evaluated over the capped horizon.
        let stay = mdp.expected_moves(&Rule::Deterministic(vec![5; mdp.n_states()]), 1000);
        assert!((stay.moves - 1000.0).abs() < 1e-9, "{}", stay.moves);
        assert!(stay.never_ends > 0.999, "{stay:?}");
    }
}

/// `E[min(T, cap)]` of a deterministic policy by brute force: the state
/// distribution stepped `cap` times through the model itself (no `Mdp`).
fn brute_force_moves(model: &utree_envs::grid::GridModel, act: &dyn Fn(&GridState) -> usize, cap: usize) -> f64 {
    use std::collections::HashMap;
    use utree::exact::Model;
    let mut dist: HashMap<u64, (GridState, f64)> = HashMap::new();
    for (s, p) in model.start_distribution() {
        dist.entry(model.code(&s)).or_insert((s, 0.0)).1 += p;
    }
    let (mut moves, mut outs) = (0.0, Vec::new());
    for _ in 0..cap {
        moves += dist.values().map(|&(_, p)| p).sum::<f64>();
        let mut next: HashMap<u64, (GridState, f64)> = HashMap::new();
        for (s, p) in dist.values() {
            outs.clear();
            model.outcomes(s, act(s), &mut outs);
            for o in outs.iter().filter(|o| !o.terminal) {
                next.entry(model.code(&o.next)).or_insert((o.next, 0.0)).1 += p * o.prob;
            }
        }
        // Mass below 1e-30 changes the moves by less than 1e-24.
        next.retain(|_, e| e.1 > 1e-30);
        dist = next;
    }
    moves
}

#[test]
fn exact_policy_evaluation_matches_brute_force_on_looping_and_slow_policies() {
    use rand::RngExt;
    use utree::exact::{Mdp, Model, Rule};
    use utree_envs::grid::GridModel;
    let all = [0.0, 0.05, 0.3, 1.0];
    for (kind, cap, shares) in [
        (Opponents::Static, 1000, &all[..]),
        (Opponents::Offender, 150, &all[..]),
        (Opponents::Offender, 1000, &all[..2]),
    ] {
        let model = GridModel::new(GridConfig::new(kind)).unwrap();
        let mdp = Mdp::build(&model).unwrap();
        let index: std::collections::HashMap<u64, usize> =
            mdp.states.iter().enumerate().map(|(i, s)| (model.code(s), i)).collect();
        let (q, _) = mdp.solve(0.95, 0.0, 1e-12, 10_000);
        let best = mdp.greedy(&q, 1e-9);
        let mut rng = rng_from_seed(7);
        // The optimal policy with a share of its states' actions replaced at
        // random: 0 ends fast, larger shares give slow and looping policies
        // (doomed states, slow escapes), which take the propagation path.
        for &share in shares {
            let pol: Vec<u16> = best
                .iter()
                .map(|&a| {
                    if rng.random_bool(share) {
                        rng.random_range(0..6)
                    } else {
                        a
                    }
                })
                .collect();
            let exact = mdp.expected_moves(&Rule::Deterministic(pol.clone()), cap);
            let act = |s: &GridState| pol[index[&model.code(s)]] as usize;
            let brute = brute_force_moves(&model, &act, cap);
            assert!(
                (exact.moves - brute).abs() < 1e-7 * brute.max(1.0),
                "{kind}, share {share}: exact {} ({exact:?}) vs brute force {brute}",
                exact.moves
            );
        }
    }
}
