//! Criterion benchmarks: environment step, tree lookup, and one leaf
//! evaluation (re-valuing 360 samples and the split search) per criterion.
//!
//! `cargo bench --bench core`

use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
use std::hint::black_box;
use utree::env::Env;
use utree::learn::{UTree, UTreeParams};
use utree::rng::rng_from_seed;
use utree::split::{Igr, Ks, Sands, Smgr};
use utree::split::{SplitParams, Splitter};
use utree::train::train;
use utree::tree::UnbiasedStore;
use utree_envs::grid::{GridFootball, Opponents};
use utree_envs::physics::PhysicsFootball;

/// Scores nothing: measures the splitter's sweep alone.
struct NullCriterion;

impl utree::split::Criterion for NullCriterion {
    fn name(&self) -> &'static str {
        "null"
    }
    fn default_threshold(&self, _store: utree::tree::StoreKind) -> f64 {
        0.0
    }
    fn needs_updates(&self) -> bool {
        false
    }
    fn score(&mut self, _c: &utree::split::CandidateStats) -> Option<utree::split::Score> {
        None
    }
}

fn trained_tree() -> UTree<Sands, UnbiasedStore> {
    let mut env = GridFootball::with_opponents(Opponents::Midfielder);
    let params = UTreeParams::new().threshold(0.01).check().unwrap();
    let mut agent = UTree::new(env.spec(), params, Sands::new(0.1).unwrap()).unwrap();
    train(&mut env, &mut agent, 20_000, 1, 1000, |_, _, _| {}).unwrap();
    agent
}

fn bench_env(c: &mut Criterion) {
    let mut g = c.benchmark_group("env");
    for kind in Opponents::ALL {
        let mut env = GridFootball::with_opponents(kind);
        let mut rng = rng_from_seed(1);
        let mut obs = Vec::with_capacity(9);
        env.reset(&mut rng, &mut obs);
        let mut t = 0usize;
        g.bench_function(format!("grid_step_{kind}"), |b| {
            b.iter(|| {
                obs.clear();
                t += 1;
                let s = env.step(t % 6, &mut rng, &mut obs);
                if s.status.is_done() {
                    obs.clear();
                    env.reset(&mut rng, &mut obs);
                }
                black_box(s.reward)
            })
        });
    }
    for kind in Opponents::ALL {
        let mut env = PhysicsFootball::with_opponents(kind);
        let mut rng = rng_from_seed(1);
        let mut obs = Vec::with_capacity(16);
        env.reset(&mut rng, &mut obs);
        let mut t = 0usize;
        g.bench_function(format!("physics_control_step_{kind}"), |b| {
            b.iter(|| {
                obs.clear();
                t += 1;
                let s = env.step((t / 7) % 6, &mut rng, &mut obs);
                if s.status.is_done() {
                    obs.clear();
                    env.reset(&mut rng, &mut obs);
                }
                black_box(s.reward)
            })
        });
    }
    g.finish();
}

fn bench_tree(c: &mut Criterion) {
    let agent = trained_tree();
    let tree = agent.tree();
    // Observations from play, so lookups follow the learned distribution.
    let mut env = GridFootball::with_opponents(Opponents::Midfielder);
    let mut rng = rng_from_seed(2);
    let mut obs = Vec::new();
    let mut all = Vec::new();
    env.reset(&mut rng, &mut obs);
    for t in 0..4096 {
        all.push(obs.clone());
        obs.clear();
        if env.step(t % 6, &mut rng, &mut obs).status.is_done() {
            obs.clear();
            env.reset(&mut rng, &mut obs);
        }
    }
    let mut i = 0;
    let mut g = c.benchmark_group("tree");
    g.bench_function(format!("lookup_{}_leaves", tree.n_leaves()), |b| {
        b.iter(|| {
            i = (i + 1) & 4095;
            black_box(tree.lookup(&all[i]))
        })
    });
    g.finish();

    // One leaf evaluation at 360 samples: the fullest leaf of the tree.
    let leaf = (0..tree.n_leaves() as u32)
        .max_by_key(|&l| tree.leaf(l).samples.len())
        .unwrap();
    assert_eq!(tree.leaf(leaf).samples.len(), 360);
    let mut t = tree.clone();
    let mut values = Vec::new();
    t.sample_values(leaf, 0.95, &mut values);
    let spec = tree.spec().clone();
    let block = tree.leaf(leaf).samples.clone();
    let coder = tree.coder().clone();
    let p = SplitParams::default();
    let mut s = Splitter::new();
    let mut g = c.benchmark_group("leaf_evaluation_360");
    g.bench_function("revalue_samples", |b| {
        b.iter_batched_ref(
            || t.clone(),
            |t| t.sample_values(leaf, 0.95, &mut values),
            BatchSize::LargeInput,
        )
    });
    let mut values = Vec::new();
    t.sample_values(leaf, 0.95, &mut values);
    let mut null = NullCriterion;
    g.bench_function("split_sweep_only", |b| {
        b.iter(|| black_box(s.best_split(&spec, &coder, &p, &mut null, &block, &values)))
    });
    let mut sands = Sands::new(0.1).unwrap();
    g.bench_function("split_search_sands", |b| {
        b.iter(|| black_box(s.best_split(&spec, &coder, &p, &mut sands, &block, &values)))
    });
    // What a learner's processing phase asks: the best split above the
    // threshold (most candidates are then bounded, not scored).
    g.bench_function("split_search_sands_above_threshold", |b| {
        b.iter(|| black_box(s.best_split_above(&spec, &coder, &p, &mut sands, &block, &values, 0.01)))
    });
    let mut smgr = Smgr::new(0.03).unwrap();
    g.bench_function("split_search_smgr", |b| {
        b.iter(|| black_box(s.best_split(&spec, &coder, &p, &mut smgr, &block, &values)))
    });
    let mut ks = Ks::new();
    g.bench_function("split_search_ks", |b| {
        b.iter(|| black_box(s.best_split(&spec, &coder, &p, &mut ks, &block, &values)))
    });
    let mut igr = Igr::new(10).unwrap();
    g.bench_function("split_search_igr", |b| {
        b.iter(|| black_box(s.best_split(&spec, &coder, &p, &mut igr, &block, &values)))
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30).measurement_time(std::time::Duration::from_secs(2)).warm_up_time(std::time::Duration::from_millis(500));
    targets = bench_env, bench_tree
}
criterion_main!(benches);
