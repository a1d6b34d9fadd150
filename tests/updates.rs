//! The learners' update extensions beyond the paper: SMDP updates on
//! abstract states (`smdp`), sample strides and sample-mean Q-values
//! (`model_q`), checked step by step against their definitions.

use utree::prelude::*;

/// A line `x in [0, 1]`: action 0 moves +0.07, action 1 moves -0.03,
/// action 2 stays; -0.01 per step, +1 and the end at `x >= 1`.
struct Line {
    spec: EnvSpec,
    x: f64,
}

impl Line {
    fn new() -> Self {
        Line {
            spec: EnvSpec {
                name: "line".into(),
                features: vec![Feature::continuous("x", 0.0, 1.0)],
                actions: vec!["up".into(), "down".into(), "stay".into()],
            },
            x: 0.0,
        }
    }
}

impl Env for Line {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }
    fn reset(&mut self, _rng: &mut Rng, obs: &mut Vec<f64>) {
        self.x = 0.0;
        obs.push(0.0);
    }
    fn step(&mut self, action: usize, _rng: &mut Rng, obs: &mut Vec<f64>) -> Step {
        self.x = (self.x + [0.07, -0.03, 0.0][action]).clamp(0.0, 1.0);
        obs.push(self.x);
        if self.x >= 1.0 {
            Step::terminated(1.0)
        } else {
            Step::running(-0.01)
        }
    }
}

fn eps(e: f64) -> EpsilonSchedule {
    EpsilonSchedule {
        start: e,
        decay: 1.0,
        min: e,
        persistence: None,
    }
}

/// A SANDS tree on the line with `p`'s settings, exploring at rate `e`.
fn line_tree(p: UTreeParams, e: f64) -> UTree<Sands, UnbiasedStore> {
    UTree::new(
        Line::new().spec(),
        p.epsilon(eps(e)).check().unwrap(),
        Sands::new(0.1).unwrap(),
    )
    .unwrap()
}

/// Drive `agent` on the line for `episodes` episodes of at most 120 steps
/// and check every step against SMDP SARSA: a Q-value changes only when
/// its segment (same state, same action) ends, and then by exactly
/// `alpha * (segment return + gamma^k Q(s', a') - Q(s, a))`. `state` names
/// the learner's abstract state of an observation, `q` reads its row.
/// Returns the segments that ended with more than one step.
fn check_smdp<A: Agent>(
    agent: &mut A,
    episodes: usize,
    alpha: f64,
    gamma: f64,
    state: impl Fn(&A, &[f64]) -> u64,
    q: impl Fn(&A, &[f64]) -> Vec<f64>,
) -> usize {
    let mut env = Line::new();
    let mut rng = rng_from_seed(7);
    let mut long = 0;
    for _ in 0..episodes {
        let mut obs = Vec::new();
        env.reset(&mut rng, &mut obs);
        let mut a = agent.begin_episode(&obs, &mut rng);
        let (mut start, mut ret, mut disc, mut k) = (obs.clone(), 0.0, 1.0, 0);
        for t in 0..120 {
            let mut next = Vec::new();
            let mut step = env.step(a, &mut rng, &mut next);
            if t == 119 && step.status == Status::Running {
                step = Step::truncated(step.reward);
            }
            let before = q(agent, &start);
            let next_before = q(agent, &next);
            let na = agent.observe(&obs, a, step, &next, &mut rng);
            ret += disc * step.reward;
            disc *= gamma;
            k += 1;
            let after = q(agent, &start);
            let goes_on = step.status == Status::Running && state(agent, &next) == state(agent, &start) && na == a;
            if goes_on {
                assert_eq!(after, before, "a Q-value changed inside a segment");
            } else {
                let boot = if step.status == Status::Terminated {
                    0.0
                } else {
                    next_before[na]
                };
                let want = before[a] + alpha * (ret + disc * boot - before[a]);
                assert!(
                    (after[a] - want).abs() < 1e-12,
                    "segment of {k} steps: {} != {want}",
                    after[a]
                );
                for b in (0..before.len()).filter(|&b| b != a) {
                    assert_eq!(after[b], before[b]);
                }
                long += (k > 1) as usize;
                (start, ret, disc, k) = (next.clone(), 0.0, 1.0, 0);
            }
            if step.status != Status::Running {
                break;
            }
            obs = next;
            a = na;
        }
        agent.end_episode(&mut rng).unwrap();
    }
    long
}

/// `check_smdp` on flat SARSA over 5 bins, with SMDP updates on or off.
fn check_sarsa(smdp: bool) -> usize {
    let env = Line::new();
    let p = SarsaParams::new().bins(5).epsilon(eps(0.2)).smdp(smdp).check().unwrap();
    let mut a = Sarsa::new(env.spec(), p).unwrap();
    check_smdp(
        &mut a,
        30,
        0.1,
        0.95,
        |a, o| a.discretizer().index(o),
        |a, o| a.q_values(o),
    )
}

#[test]
fn smdp_sarsa_updates_a_cell_once_per_segment() {
    let long = check_sarsa(true);
    assert!(long > 30, "only {long} segments of more than one step");
}

#[test]
fn smdp_utree_updates_a_leaf_once_per_segment() {
    let p = UTreeParams::new()
        .capacity(60)
        .min_leaf_samples(30)
        .threshold(-1.0)
        .smdp(true);
    let mut a = line_tree(p, 0.2);
    let long = check_smdp(
        &mut a,
        30,
        0.1,
        0.95,
        |a, o| a.tree().lookup(o) as u64,
        |a, o| a.tree().q(a.tree().lookup(o)).to_vec(),
    );
    assert!(a.stats().leaves > 2, "the tree never split: {:?}", a.stats());
    assert!(long > 30, "only {long} segments of more than one step");
    a.tree().check_invariants().unwrap();
}

#[test]
fn without_smdp_every_step_is_a_segment() {
    // The same check with SMDP off must fail: one-step SARSA changes a
    // Q-value inside what would be a segment.
    assert!(std::panic::catch_unwind(|| check_sarsa(false)).is_err());
}

/// One episode of at most 120 steps; returns its length.
fn episode<A: Agent>(agent: &mut A) -> usize {
    let mut env = TimeLimit::new(Line::new(), 120);
    let log = train(&mut env, agent, 1, 0, 1, |_, _, _| {}).unwrap();
    log.moves[0] as usize
}

#[test]
fn a_sample_stride_stores_every_nth_step() {
    for (stride, k) in [(1u32, 1u8), (3, 1), (4, 5)] {
        let p = UTreeParams::new()
            .capacity(1000)
            .min_leaf_samples(1000)
            .sample_stride(stride)
            .sample_steps(k);
        let mut a = line_tree(p, 0.5);
        let n = episode(&mut a);
        assert_eq!(
            a.stats().samples,
            n.div_ceil(stride as usize),
            "stride {stride}, {k}-step samples"
        );
    }
    assert!(UTreeParams::new().sample_stride(0).check().is_err());
}

#[test]
fn model_q_sets_a_leaf_to_its_sample_means() {
    for model_q in [false, true] {
        let p = UTreeParams::new().capacity(600).min_leaf_samples(600).model_q(model_q);
        let mut a = line_tree(p, 0.5);
        let mut rng = rng_from_seed(3);
        let mut env = TimeLimit::new(Line::new(), 120);
        let mut obs = Vec::new();
        env.reset(&mut rng, &mut obs);
        let mut act = a.begin_episode(&obs, &mut rng);
        loop {
            let mut next = Vec::new();
            let step = env.step(act, &mut rng, &mut next);
            act = a.observe(&obs, act, step, &next, &mut rng);
            obs = next;
            if step.status != Status::Running {
                break;
            }
        }
        // The means of the samples' values under the Q-values learned so far.
        let mut tree = a.tree().clone();
        let mut values = Vec::new();
        tree.sample_values(0, 0.95, false, &mut values);
        let (mut sum, mut n) = ([0.0; 3], [0usize; 3]);
        for (i, v) in values.iter().enumerate() {
            sum[tree.leaf(0).samples.action(i)] += v;
            n[tree.leaf(0).samples.action(i)] += 1;
        }
        let old = tree.q(0).to_vec();
        a.end_episode(&mut rng).unwrap();
        for x in 0..3 {
            let q = a.tree().q(0)[x];
            if model_q && n[x] >= 3 {
                assert!((q - sum[x] / n[x] as f64).abs() < 1e-12, "action {x}: {q} vs mean");
            } else {
                assert_eq!(q, old[x], "action {x} moved without model_q or samples");
            }
        }
        assert!(n.iter().filter(|&&c| c >= 3).count() >= 2);
    }
}
