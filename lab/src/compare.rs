//! A benchmark against flat SARSA for any [`Env`]: every method on every
//! seed (in parallel on the rayon pool), each final policy played frozen,
//! then per method the mean ± 95% CI of the success rate, episode length,
//! return, leaves and time, and per tree method its difference to flat
//! SARSA paired by seed.
//!
//! ```no_run
//! use utree::split::Method;
//! use utree::train::RunConfig;
//! use utree_envs::grid::{GridFootball, Opponents};
//! use utree_lab::compare::{compare, Settings};
//!
//! let settings = Settings::new(vec![Method::Sarsa, Method::Sands], vec![1, 2, 3]);
//! let cmp = compare(
//!     &settings,
//!     |_seed| Ok(GridFootball::with_opponents(Opponents::Static)),
//!     |method, seed| Ok(RunConfig::new(method, 20_000, seed)),
//! )
//! .unwrap();
//! println!("{}", cmp.table());
//! ```

use crate::api::{derive_seed, rng_from_seed, Env, Method, RunConfig, RunResult};
use crate::schedule::{longest_first, Journal};
use crate::stats::{fmt_ci, mean_ci, paired, Paired};
use indicatif::{ProgressBar, ProgressStyle};
use serde::{Deserialize, Serialize};
use serde_json::json;
use std::path::PathBuf;
use utree::train::{evaluate, run};

/// What to compare and how to report it.
#[derive(Debug, Clone)]
pub struct Settings {
    /// The methods; flat SARSA is the baseline of the paired differences
    /// when it is among them.
    pub methods: Vec<Method>,
    /// The seeds: every method runs once on each.
    pub seeds: Vec<u64>,
    /// Episodes of each final policy played frozen (greedy, no learning),
    /// on the same starts for every method; 0 skips the evaluation.
    pub eval_episodes: usize,
    /// Step limit of a frozen episode (a greedy policy may loop forever).
    pub eval_max_steps: u32,
    /// Append each finished run as one JSON line to this file.
    pub runs_file: Option<PathBuf>,
    /// No progress bar.
    pub quiet: bool,
}

impl Settings {
    /// `methods` x `seeds`, 100 frozen greedy episodes of at most 10,000
    /// steps, no runs file, a progress bar.
    pub fn new(methods: Vec<Method>, seeds: Vec<u64>) -> Self {
        Settings {
            methods,
            seeds,
            eval_episodes: 100,
            eval_max_steps: 10_000,
            runs_file: None,
            quiet: false,
        }
    }

    /// Settings from a command line's lists: comma-separated methods
    /// (`sarsa,sands,smgr`) and seeds ([`parse_seeds`]), checked
    /// ([`Settings::validate`]).
    pub fn parse(methods: &str, seeds: &str) -> Result<Self, String> {
        let methods = methods
            .split(',')
            .map(|m| Method::parse(m.trim()).map_err(|e| e.to_string()))
            .collect::<Result<_, _>>()?;
        let s = Settings::new(methods, parse_seeds(seeds)?);
        s.validate()?;
        Ok(s)
    }

    /// Refuse an empty or repeated method or seed list.
    pub fn validate(&self) -> Result<(), String> {
        if self.methods.is_empty() {
            return Err("compare needs at least one method".into());
        }
        if self.seeds.is_empty() {
            return Err("compare needs at least one seed".into());
        }
        for (i, m) in self.methods.iter().enumerate() {
            if self.methods[..i].contains(m) {
                return Err(format!("method `{}` is listed twice", m.name()));
            }
        }
        for (i, s) in self.seeds.iter().enumerate() {
            if self.seeds[..i].contains(s) {
                return Err(format!("seed {s} is listed twice"));
            }
        }
        if self.eval_episodes > 0 && self.eval_max_steps == 0 {
            return Err("eval_max_steps must be at least 1".into());
        }
        Ok(())
    }
}

/// A final policy played frozen and greedily.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Greedy {
    /// Fraction of the episodes whose last step reached the task's goal.
    pub success_rate: f64,
    /// Mean episode length.
    pub mean_length: f64,
    /// Mean undiscounted return.
    pub mean_return: f64,
    /// Episodes played.
    pub episodes: usize,
}

/// One run of a comparison: the library's run result and the frozen greedy
/// evaluation of its final policy.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Run {
    /// The run's figures (method and seed included).
    #[serde(flatten)]
    pub result: RunResult,
    /// The final policy played greedily (absent when not evaluated).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub greedy: Option<Greedy>,
}

/// The runs of a comparison, in method then seed order.
#[derive(Debug, Clone)]
pub struct Comparison {
    /// Methods, in the order given.
    pub methods: Vec<Method>,
    /// Every run.
    pub runs: Vec<Run>,
}

/// Seeds as a command line gives them: a range `1-5` or a list `1,2,7`
/// (ranges go up, by at most 10,000 seeds).
pub fn parse_seeds(s: &str) -> Result<Vec<u64>, String> {
    let bad = |p: &str| format!("--seeds: `{p}` is not a seed or a range like 1-5");
    let mut seeds = Vec::new();
    for part in s.split(',').map(str::trim).filter(|p| !p.is_empty()) {
        match part.split_once('-') {
            Some((a, b)) => {
                let (a, b): (u64, u64) = (a.parse().map_err(|_| bad(part))?, b.parse().map_err(|_| bad(part))?);
                if b < a || b - a >= 10_000 {
                    return Err(format!(
                        "--seeds: the range `{part}` must go up, by at most 10,000 seeds"
                    ));
                }
                seeds.extend(a..=b);
            }
            None => seeds.push(part.parse().map_err(|_| bad(part))?),
        }
    }
    Ok(seeds)
}

impl Comparison {
    /// Write `table.md`, `summary.json` ([`Comparison::json`]) and
    /// `curves.svg` into `out` (created if needed).
    pub fn write(&self, out: &std::path::Path) -> Result<(), String> {
        let err = |e: std::io::Error| format!("cannot write into {}: {e}", out.display());
        std::fs::create_dir_all(out).map_err(err)?;
        std::fs::write(out.join("table.md"), self.table()).map_err(err)?;
        std::fs::write(out.join("summary.json"), self.json().to_string()).map_err(err)?;
        self.plot(&out.join("curves.svg"))
    }

    /// The comparison of the runs of a JSON-lines runs file (what
    /// [`compare`] appends), methods in the order they first appear.
    pub fn from_runs(text: &str) -> Result<Self, String> {
        let mut runs: Vec<Run> = Vec::new();
        for (i, line) in text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty()) {
            runs.push(serde_json::from_str(line).map_err(|e| format!("line {}: not a run record: {e}", i + 1))?);
        }
        let mut methods: Vec<Method> = Vec::new();
        for r in &runs {
            if !methods.contains(&r.result.method) {
                methods.push(r.result.method);
            }
        }
        if runs.is_empty() {
            return Err("the file holds no runs".into());
        }
        Ok(Comparison { methods, runs })
    }
}

/// Run every method of `settings` on every seed. `make_env(seed)` builds a
/// fresh environment for a run, `config(method, seed)` its configuration
/// (the run's seed must be `seed`). Runs go in parallel on the rayon pool;
/// each has its own seeded streams, so the results do not depend on the
/// thread count. Each finished run is appended to `settings.runs_file` at
/// once, so an interrupted comparison keeps what it finished.
pub fn compare<E, M, C>(settings: &Settings, make_env: M, config: C) -> Result<Comparison, String>
where
    E: Env,
    M: Fn(u64) -> Result<E, String> + Sync,
    C: Fn(Method, u64) -> Result<RunConfig, String> + Sync,
{
    settings.validate()?;
    let jobs: Vec<(Method, u64, RunConfig)> = settings
        .methods
        .iter()
        .flat_map(|&m| settings.seeds.iter().map(move |&s| (m, s)))
        .map(|(m, s)| config(m, s).map(|c| (m, s, c)))
        .collect::<Result<_, _>>()?;
    for (m, s, c) in &jobs {
        if c.method != *m || c.seed != *s {
            return Err(format!(
                "config({}, {s}) returned a run of {} seed {}",
                m.name(),
                c.method.name(),
                c.seed
            ));
        }
    }
    let journal = match &settings.runs_file {
        Some(path) => {
            if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
                std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
            }
            std::fs::write(path, "").map_err(|e| format!("cannot write {}: {e}", path.display()))?;
            Some(Journal::open(path, false)?)
        }
        None => None,
    };
    let total: u64 = jobs.iter().map(|j| j.2.episodes as u64).sum();
    let pb = if settings.quiet {
        ProgressBar::hidden()
    } else {
        let pb = ProgressBar::new(total);
        let style =
            ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {pos}/{len} episodes, {msg} (eta {eta})")
                .map_err(|e| e.to_string())?
                .progress_chars("=> ");
        pb.set_style(style);
        pb
    };
    let done = std::sync::atomic::AtomicUsize::new(0);
    let results = longest_first(
        &jobs,
        |j| if j.0 == Method::Sarsa { 1.0 } else { 2.0 },
        |(_, seed, cfg)| -> Result<Run, String> {
            let mut env = make_env(*seed)?;
            let (result, trained) = run(&mut env, cfg, |ep, _| {
                if ep % 64 == 63 {
                    pb.inc(64);
                }
            })
            .map_err(|e| format!("{} seed {seed}: {e}", cfg.method.name()))?;
            pb.inc(cfg.episodes as u64 % 64);
            let greedy = match settings.eval_episodes {
                0 => None,
                n => Some(frozen_greedy(
                    &mut env,
                    trained.freeze().policy(),
                    n,
                    settings.eval_max_steps,
                    *seed,
                )?),
            };
            let run = Run { result, greedy };
            if let Some((j, _)) = &journal {
                let line = serde_json::to_string(&run).map_err(|e| e.to_string())?;
                j.append(&(line + "\n"))?;
            }
            let k = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            pb.set_message(format!("{k}/{} runs", jobs.len()));
            Ok(run)
        },
    );
    pb.finish_and_clear();
    let runs = results.into_iter().collect::<Result<Vec<_>, _>>()?;
    if let (Some((j, _)), Some(path)) = (journal, &settings.runs_file) {
        let text: String = runs
            .iter()
            .map(|r| serde_json::to_string(r).map(|l| l + "\n"))
            .collect::<Result<_, _>>()
            .map_err(|e| e.to_string())?;
        std::fs::write(path, text).map_err(|e| format!("cannot write {}: {e}", path.display()))?;
        j.finish();
    }
    Ok(Comparison {
        methods: settings.methods.clone(),
        runs,
    })
}

/// Play `episodes` greedy episodes of `agent` without learning, on starts
/// drawn from `seed` alone (the same for every method).
fn frozen_greedy<E: Env>(
    env: &mut E,
    policy: &dyn crate::api::Policy,
    episodes: usize,
    max_steps: u32,
    seed: u64,
) -> Result<Greedy, String> {
    let mut env_rng = rng_from_seed(derive_seed(seed, "compare-evaluation"));
    let mut act_rng = rng_from_seed(derive_seed(seed, "compare-evaluation-actions"));
    let e = evaluate(env, policy, episodes, 0.0, &mut env_rng, &mut act_rng, max_steps).map_err(|e| e.to_string())?;
    let n = episodes.max(1) as f64;
    Ok(Greedy {
        success_rate: e.successes as f64 / n,
        mean_length: e.steps as f64 / n,
        mean_return: e.ret / n,
        episodes,
    })
}

/// A figure of one run, by name (the JSON keys of [`Comparison::json`]).
fn figure(r: &Run, key: &str) -> Option<f64> {
    Some(match key {
        "success_rate" => r.result.success_rate_last,
        "mean_steps" => r.result.mean_length_last,
        "mean_return" => r.result.mean_return_last,
        "leaves" => r.result.leaves as f64,
        "wall_s" => r.result.wall_s,
        "greedy_success_rate" => r.greedy?.success_rate,
        "greedy_return" => r.greedy?.mean_return,
        "greedy_steps" => r.greedy?.mean_length,
        _ => return None,
    })
}

/// The figures summarised per method, with their JSON keys.
const FIGURES: [&str; 8] = [
    "success_rate",
    "mean_steps",
    "mean_return",
    "leaves",
    "wall_s",
    "greedy_success_rate",
    "greedy_return",
    "greedy_steps",
];

impl Comparison {
    /// The runs of method `m`.
    pub fn of(&self, m: Method) -> impl Iterator<Item = &Run> {
        self.runs.iter().filter(move |r| r.result.method == m)
    }

    /// `(seed, figure)` of method `m`'s runs (`key` as in [`Comparison::json`]).
    pub fn by_seed(&self, m: Method, key: &str) -> Vec<(u64, f64)> {
        self.of(m)
            .filter_map(|r| figure(r, key).map(|v| (r.result.seed, v)))
            .collect()
    }

    /// Mean and 95% CI half-width of a figure over method `m`'s seeds.
    pub fn mean_ci(&self, m: Method, key: &str) -> (f64, f64) {
        let xs: Vec<f64> = self.by_seed(m, key).into_iter().map(|(_, v)| v).collect();
        mean_ci(&xs)
    }

    /// Method `m` minus flat SARSA on `key`, paired by seed (`None`
    /// without flat SARSA among the methods or for SARSA itself).
    pub fn paired(&self, m: Method, key: &str) -> Option<Paired> {
        (m != Method::Sarsa && self.methods.contains(&Method::Sarsa)).then(|| {
            paired(
                &self.by_seed(m, key),
                &self.by_seed(Method::Sarsa, key),
                key != "mean_steps",
            )
        })
    }

    /// A markdown table: per method the means ± 95% CI over the seeds, and
    /// the paired difference to flat SARSA of the success rate while
    /// learning (seeds ahead).
    pub fn table(&self) -> String {
        let seeds = self
            .runs
            .iter()
            .map(|r| r.result.seed)
            .collect::<std::collections::BTreeSet<_>>();
        let episodes = self.runs.first().map_or(0, |r| r.result.episodes);
        let mut s = format!(
            "{} episodes per run, {} seeds; while learning: the last 10% of the episodes; greedy: the final policy frozen; mean ± 95% CI over the seeds\n\n",
            episodes,
            seeds.len()
        );
        s.push_str("| method | success rate | steps | return | greedy success | greedy return | leaves / cells | s per run | success - SARSA, paired |\n");
        s.push_str("|---|---|---|---|---|---|---|---|---|\n");
        for &m in &self.methods {
            let c = |k: &str, d: usize| fmt_ci(self.mean_ci(m, k), d);
            let p = self
                .paired(m, "success_rate")
                .map_or("-".to_string(), |p| p.to_string());
            s.push_str(&format!(
                "| {} | {} | {} | {} | {} | {} | {} | {:.2} | {} |\n",
                m.name().to_uppercase(),
                c("success_rate", 3),
                c("mean_steps", 1),
                c("mean_return", 3),
                c("greedy_success_rate", 3),
                c("greedy_return", 3),
                c("leaves", 0),
                self.mean_ci(m, "wall_s").0,
                p
            ));
        }
        s
    }

    /// The summary as JSON: `{"methods": {"<m>": {"<figure>": {"mean", "ci95"}, ...,
    /// "wall_s": ..}}, "paired": {"<m>-sarsa": {"mean", "ci95", "ahead", "n"}}}`,
    /// the paired differences on the success rate while learning.
    pub fn json(&self) -> serde_json::Value {
        let num = |x: f64| {
            if x.is_finite() {
                json!(x)
            } else {
                serde_json::Value::Null
            }
        };
        let mut methods = serde_json::Map::new();
        let mut pairs = serde_json::Map::new();
        for &m in &self.methods {
            let mut o = serde_json::Map::new();
            for key in FIGURES {
                let (mean, ci) = self.mean_ci(m, key);
                if key == "wall_s" {
                    o.insert(key.into(), num(mean));
                } else if !mean.is_nan() {
                    o.insert(key.into(), json!({"mean": num(mean), "ci95": num(ci)}));
                }
            }
            o.insert("goal_rate".into(), o["success_rate"].clone());
            o.insert("seeds".into(), json!(self.of(m).count()));
            methods.insert(m.name().into(), serde_json::Value::Object(o));
            if let Some(p) = self.paired(m, "success_rate") {
                pairs.insert(
                    format!("{}-sarsa", m.name()),
                    json!({"mean": num(p.mean), "ci95": num(p.ci), "ahead": p.ahead, "n": p.n}),
                );
            }
        }
        json!({"methods": methods, "paired": pairs})
    }

    /// Learning curves, mean over the seeds with 95% bands, one line per
    /// method: success rate, episode length and leaves per block of
    /// episodes, as one SVG.
    pub fn plot(&self, path: &std::path::Path) -> Result<(), String> {
        use crate::plot::{mean_line, panels, Panel};
        let every = self.runs.first().map_or(1, |r| r.result.curve_every.max(1)) as f64;
        let episodes = self.runs.iter().map(|r| r.result.episodes).max().unwrap_or(1) as f64;
        let leaves: Vec<(Method, Vec<f64>)> = self
            .runs
            .iter()
            .map(|r| {
                (
                    r.result.method,
                    r.result.leaves_curve.iter().map(|&l| l as f64).collect(),
                )
            })
            .collect();
        let line = |m: Method, curve: &dyn Fn(&Run) -> &[f64]| {
            let curves: Vec<&[f64]> = self.of(m).map(curve).collect();
            mean_line(m, &curves, every)
        };
        let top = |lines: &[crate::plot::Line]| {
            lines
                .iter()
                .flat_map(|l| l.points.iter().map(|p| p.1).chain(l.band.iter().map(|b| b.2)))
                .fold(1e-9, f64::max)
                * 1.05
        };
        let success: Vec<_> = self
            .methods
            .iter()
            .map(|&m| line(m, &|r| &r.result.success_curve))
            .collect();
        let length: Vec<_> = self
            .methods
            .iter()
            .map(|&m| line(m, &|r| &r.result.length_curve))
            .collect();
        let size: Vec<_> = self
            .methods
            .iter()
            .map(|&m| {
                let curves: Vec<&[f64]> = leaves.iter().filter(|(mm, _)| *mm == m).map(|(_, c)| &c[..]).collect();
                mean_line(m, &curves, every)
            })
            .collect();
        let panel = |caption: &str, y: &str, lines: Vec<crate::plot::Line>| Panel {
            caption: caption.into(),
            x_desc: "episodes".into(),
            y_desc: y.into(),
            max: (episodes, top(&lines)),
            lines,
        };
        let all = [
            panel("success rate while learning", "fraction of episodes", success),
            panel("episode length", "steps", length),
            panel("leaves / visited cells", "states", size),
        ];
        panels(path, 1500, &all).map_err(|e| format!("cannot draw {}: {e}", path.display()))
    }
}
