//! A leaf the greedy policy avoids can still split: the patience rule
//! ([`Extensions::patience`](utree::learn::Extensions::patience)).
//!
//! The task: an episode starts at a door, on a cell drawn uniformly from
//! 0..8. `leave` ends the episode with 0; `enter` steps into the room, onto
//! the same cell. In the room every action ends the episode: `take` on cell
//! 7 wins +1, anything else loses -1. Entering is worth +1 from cell 7 and
//! -1 elsewhere, so the optimal policy enters from cell 7 only.
//!
//! The trap: while the room is one leaf, its Q-values are those of the
//! mixed cells (about -0.75), so `enter` looks worse than `leave` from
//! every start, the greedy policy stays out and only exploration brings
//! samples into the room. Under the paper's rule the room waits for
//! `min_leaf_samples` before its first evaluation, and at this budget it
//! never gets them: it never splits, cell 7 is never told apart, and the
//! greedy policy never enters. With patience the room is evaluated on what
//! it holds, splits off cell 7, and the greedy policy enters from it.

use utree::prelude::*;

/// The door-and-room task of the module doc.
struct Room {
    spec: EnvSpec,
    cell: i64,
    inside: bool,
}

impl Room {
    fn new() -> Self {
        Room {
            spec: EnvSpec {
                name: "room".into(),
                features: vec![Feature::discrete("inside", 0, 1), Feature::discrete("cell", 0, 7)],
                actions: vec!["leave/take".into(), "enter/drop".into()],
            },
            cell: 0,
            inside: false,
        }
    }
    fn push(&self, obs: &mut Vec<f64>) {
        obs.push(f64::from(u8::from(self.inside)));
        obs.push(self.cell as f64);
    }
}

impl Env for Room {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }
    fn reset(&mut self, rng: &mut Rng, obs: &mut Vec<f64>) {
        self.cell = rng.random_range(0..8);
        self.inside = false;
        self.push(obs);
    }
    fn step(&mut self, action: usize, _rng: &mut Rng, obs: &mut Vec<f64>) -> Step {
        if !self.inside {
            if action == 0 {
                self.push(obs);
                return Step::terminated(0.0);
            }
            self.inside = true;
            self.push(obs);
            return Step::running(0.0);
        }
        self.push(obs);
        if self.cell == 7 && action == 0 {
            Step::success(1.0)
        } else {
            Step::terminated(-1.0)
        }
    }
}

/// Train SANDS on the room for 8,000 episodes at a constant 10%
/// exploration, with `patience`; return the tree and whether the greedy
/// policy enters from cell 7 and stays out from cell 0.
fn learn(patience: Option<u64>, seed: u64) -> (UTree<Sands, UnbiasedStore>, bool) {
    let mut env = Room::new();
    let p = UTreeParams::new()
        .epsilon(EpsilonSchedule {
            start: 0.1,
            decay: 1.0,
            min: 0.1,
            hold: None,
        })
        .patience(patience)
        .check()
        .unwrap();
    let mut a = UTree::<_, UnbiasedStore>::new(env.spec(), p, Sands::new(0.1).unwrap()).unwrap();
    train(&mut env, &mut a, 8000, seed, 100, |_, _, _| {}).unwrap();
    a.tree().check_invariants().unwrap();
    let right = a.greedy_action(&[0.0, 7.0]) == 1 && a.greedy_action(&[0.0, 0.0]) == 0;
    (a, right)
}

/// The room's leaves: those holding observations with `inside = 1`.
fn room_leaves(a: &UTree<Sands, UnbiasedStore>) -> Vec<u32> {
    let mut v: Vec<u32> = (0..8).map(|c| a.tree().lookup(&[1.0, c as f64])).collect();
    v.sort_unstable();
    v.dedup();
    v
}

/// The room cells that share cell 7's leaf.
fn cells_with_7(a: &UTree<Sands, UnbiasedStore>) -> usize {
    let l7 = a.tree().lookup(&[1.0, 7.0]);
    (0..8).filter(|&c| a.tree().lookup(&[1.0, c as f64]) == l7).count()
}

#[test]
fn without_patience_the_greedy_policy_never_learns_the_avoided_room() {
    for seed in 1..=5 {
        let (a, right) = learn(None, seed);
        let l7 = a.tree().lookup(&[1.0, 7.0]);
        let held = a.tree().leaf(l7).samples.len();
        assert!(held < 240, "seed {seed}: cell 7's leaf filled ({held} samples)");
        let take = a.tree().q(l7)[0];
        assert!(take < 0.5, "seed {seed}: cell 7's take is valued {take} (it wins 1)");
        assert!(
            !right,
            "seed {seed}: the greedy policy learned the room without patience"
        );
    }
}

#[test]
fn with_patience_the_avoided_room_splits_and_the_greedy_policy_enters() {
    // Patience 2,000 episodes: a quarter of the budget, the library's default.
    let mut right_seeds = 0;
    for seed in 1..=5 {
        let (a, right) = learn(Some(2000), seed);
        assert!(room_leaves(&a).len() > 1, "seed {seed}: the room never split");
        right_seeds += usize::from(right && cells_with_7(&a) == 1);
    }
    assert!(
        right_seeds >= 4,
        "the greedy policy enters from cell 7 only on {right_seeds} of 5 seeds"
    );
}
