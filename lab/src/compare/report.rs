//! What a comparison reports: per method the means ± 95% CI of its
//! figures, the paired differences to flat SARSA, as a markdown table and
//! a JSON summary; the final policies' returns in each act mode and how
//! often each mode was best, as a second table and in the summary; the
//! learning curves; and the frozen greedy score against the size of the
//! learned policy, with reference policies measured on the same starts
//! ([`reference_point`]).

use super::{frozen::greedy as frozen_greedy, Comparison, Run, Settings};
use crate::api::{ActMode, Env, Method, Policy};
use crate::modes::column;
use crate::plot::{Reference, SizeSeries};
use crate::stats::{fmt_ci, mean_ci, paired, Paired};
use serde_json::json;
use std::path::Path;

/// The frozen greedy figure of a size plot ([`Comparison::plot_size_return`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum GreedyFigure {
    /// Mean undiscounted return per episode.
    #[default]
    Return,
    /// Fraction of the episodes that reached the task's goal.
    SuccessRate,
}

impl GreedyFigure {
    /// Its key in [`Comparison::json`].
    pub fn key(self) -> &'static str {
        match self {
            GreedyFigure::Return => "greedy_return",
            GreedyFigure::SuccessRate => "greedy_success_rate",
        }
    }

    /// Its name in a plot.
    pub fn name(self) -> &'static str {
        match self {
            GreedyFigure::Return => "return",
            GreedyFigure::SuccessRate => "success rate",
        }
    }
}

impl Comparison {
    /// Write `table.md` ([`Comparison::table`]), `modes.md`
    /// ([`Comparison::modes_table`]), `summary.json` ([`Comparison::json`]),
    /// `curves.svg` ([`Comparison::plot`]) and `size.svg`
    /// ([`Comparison::plot_size_return`] of the frozen greedy return, no
    /// references) into `out` (created if needed).
    pub fn write(&self, out: &Path) -> Result<(), String> {
        self.write_with(out, &[])
    }

    /// [`write`](Self::write), with `references` drawn in `size.svg`
    /// (checked first: nothing is written when one cannot be drawn).
    pub fn write_with(&self, out: &Path, references: &[Reference]) -> Result<(), String> {
        check_references(references, GreedyFigure::Return)?;
        let err = |e: std::io::Error| format!("cannot write into {}: {e}", out.display());
        std::fs::create_dir_all(out).map_err(err)?;
        std::fs::write(out.join("table.md"), self.table()).map_err(err)?;
        std::fs::write(out.join("modes.md"), self.modes_table()).map_err(err)?;
        std::fs::write(out.join("summary.json"), self.json().to_string()).map_err(err)?;
        self.plot(&out.join("curves.svg"))?;
        self.plot_size_return(&out.join("size.svg"), references, GreedyFigure::Return)
    }

    /// The comparison of the runs of a JSON-lines runs file (what
    /// [`compare`](super::compare) writes, records of older versions
    /// included), methods in the order they first appear.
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
        let policies = vec![None; runs.len()];
        Ok(Comparison {
            methods,
            runs,
            policies,
        })
    }
}

/// Refuse a reference of a size plot without a label, with a size below
/// 1 leaf or not finite, or with a score that is not finite.
fn check_references(references: &[Reference], figure: GreedyFigure) -> Result<(), String> {
    for r in references {
        if r.label.trim().is_empty() {
            return Err("a reference of the size plot needs a label".into());
        }
        let sized = r.leaves.is_none_or(|l| l.is_finite() && l >= 1.0);
        if !(sized && r.value.is_finite()) {
            let leaves = r.leaves.map_or("no".to_string(), |l| l.to_string());
            return Err(format!(
                "reference `{}`: {leaves} leaves and {} {} cannot be drawn; give at least 1 leaf (or none) and a finite {}",
                r.label,
                figure.name(),
                r.value,
                figure.name()
            ));
        }
    }
    Ok(())
}

/// A policy known from elsewhere (a hand-written tree or controller) as a
/// reference of the size plot, labelled `label`, of size `leaves` (`None`:
/// drawn as a level line): its frozen greedy mean return over the episodes
/// every run's final policy is played on, `settings.eval_episodes` from the
/// evaluation starts of each seed of `settings` (at most
/// `settings.eval_max_steps` steps each), so that it is measured on the
/// same starts as the runs' points. `env` is the task, in the state a
/// comparison builds it. Errors: no evaluation episodes, a policy for
/// another spec, or a failing episode.
pub fn reference_point<E: Env>(
    settings: &Settings,
    env: &mut E,
    policy: &dyn Policy,
    label: &str,
    leaves: Option<f64>,
) -> Result<Reference, String> {
    if settings.eval_episodes == 0 || settings.seeds.is_empty() {
        return Err(format!(
            "reference `{label}`: the settings play no evaluation episodes to measure it on \
             ({} seeds, eval_episodes = {})",
            settings.seeds.len(),
            settings.eval_episodes
        ));
    }
    let mut sum = 0.0;
    for &seed in &settings.seeds {
        let g = frozen_greedy(env, policy, settings.eval_episodes, settings.eval_max_steps, seed)
            .map_err(|e| format!("reference `{label}`, seed {seed}: {e}"))?;
        sum += g.mean_return;
    }
    let reference = Reference {
        label: label.to_string(),
        leaves,
        value: sum / settings.seeds.len() as f64,
    };
    check_references(std::slice::from_ref(&reference), GreedyFigure::Return)?;
    Ok(reference)
}

/// A figure of one run, by name (the JSON keys of [`Comparison::json`]).
fn figure_of(r: &Run, key: &str) -> Option<f64> {
    Some(match key {
        "success_rate" => r.result.success_rate_last,
        "mean_steps" => r.result.mean_length_last,
        "mean_return" => r.result.mean_return_last,
        "leaves" => r.result.leaves as f64,
        "frozen_leaves" => r.frozen_leaves? as f64,
        "wall_s" => r.result.wall_s,
        "greedy_success_rate" => r.greedy?.success_rate,
        "greedy_return" => r.greedy?.mean_return,
        "greedy_steps" => r.greedy?.mean_length,
        "softmax_tau" => r.modes.iter().find_map(|m| match m.mode {
            ActMode::Softmax { tau } => Some(tau),
            _ => None,
        })?,
        _ => return None,
    })
}

/// A figure of one run in the act mode of column `col` ([`column`]):
/// `success_rate`, `mean_return` or `mean_length`.
fn mode_figure_of(r: &Run, col: &str, key: &str) -> Option<f64> {
    let m = r.modes.iter().find(|m| column(&m.mode) == col)?;
    Some(match key {
        "success_rate" => m.success_rate,
        "mean_return" => m.mean_return,
        "mean_length" => m.mean_length,
        _ => return None,
    })
}

/// The figures of a mode summarised per method, with their JSON keys.
const MODE_FIGURES: [&str; 3] = ["mean_return", "success_rate", "mean_length"];

/// The figures summarised per method, with their JSON keys: the keys
/// [`Comparison::mean_ci`], [`Comparison::by_seed`] and
/// [`Comparison::paired`] take (and `softmax_tau`). Returns are
/// undiscounted; `leaves` counts a tree's leaves or a table's visited
/// cells.
pub const FIGURES: [&str; 9] = [
    "success_rate",
    "mean_steps",
    "mean_return",
    "leaves",
    "frozen_leaves",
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
            .filter_map(|r| figure_of(r, key).map(|v| (r.result.seed, v)))
            .collect()
    }

    /// Mean and 95% CI half-width of a figure over method `m`'s seeds.
    pub fn mean_ci(&self, m: Method, key: &str) -> (f64, f64) {
        let xs: Vec<f64> = self.by_seed(m, key).into_iter().map(|(_, v)| v).collect();
        mean_ci(&xs)
    }

    /// Method `m` minus flat SARSA on `key`, paired by seed (`None`
    /// without flat SARSA among the methods, for SARSA itself, or for a key
    /// not in [`FIGURES`]; [`paired_checked`](Self::paired_checked) says
    /// which).
    pub fn paired(&self, m: Method, key: &str) -> Option<Paired> {
        self.paired_checked(m, key).ok()
    }

    /// [`paired`](Self::paired), with an error that names what is missing:
    /// an unknown key (the valid ones listed), no flat SARSA to pair with,
    /// or SARSA itself.
    pub fn paired_checked(&self, m: Method, key: &str) -> Result<Paired, String> {
        if !FIGURES.contains(&key) && key != "softmax_tau" {
            return Err(format!("no figure `{key}`; the figures are {}", FIGURES.join(", ")));
        }
        if m == Method::Sarsa || !self.methods.contains(&Method::Sarsa) {
            return Err(format!(
                "no paired difference for {}: flat SARSA must be among the methods, and the method another one",
                m.name()
            ));
        }
        Ok(paired(
            &self.by_seed(m, key),
            &self.by_seed(Method::Sarsa, key),
            key != "mean_steps",
        ))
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
            "{} episodes per run, {} seeds; while learning: the last 10% of the episodes; greedy: the final policy frozen; returns undiscounted; leaves / cells: the learned tree's leaves and the frozen (compacted) one's, or the table's visited cells; mean ± 95% CI over the seeds\n\n",
            episodes,
            seeds.len()
        );
        s.push_str("| method | success rate | steps | return | greedy success | greedy return | leaves / cells: learned / frozen | s per run | success - SARSA, paired |\n");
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
                self.leaves(m),
                self.mean_ci(m, "wall_s").0,
                p
            ));
        }
        s
    }

    /// Method `m`'s leaves (visited cells of a flat table), the learned
    /// and the frozen ones, mean ± 95% CI: `learned / frozen` (`-` for
    /// the frozen ones of records written without them).
    fn leaves(&self, m: Method) -> String {
        let frozen = self.mean_ci(m, "frozen_leaves");
        let frozen = if frozen.0.is_nan() {
            "-".to_string()
        } else {
            fmt_ci(frozen, 0)
        };
        format!("{} / {frozen}", fmt_ci(self.mean_ci(m, "leaves"), 0))
    }

    /// The act modes among the runs, as columns ([`column()`]), in the order
    /// they first appear.
    pub fn mode_columns(&self) -> Vec<String> {
        let mut cols: Vec<String> = Vec::new();
        for m in self.runs.iter().flat_map(|r| &r.modes) {
            let c = column(&m.mode);
            if !cols.contains(&c) {
                cols.push(c);
            }
        }
        cols
    }

    /// Mean and 95% CI half-width over method `m`'s seeds of a figure
    /// (`mean_return`, `success_rate`, `mean_length`) in the act mode of
    /// column `col`, over the runs evaluated in it.
    pub fn mode_mean_ci(&self, m: Method, col: &str, key: &str) -> (f64, f64) {
        let xs: Vec<f64> = self.of(m).filter_map(|r| mode_figure_of(r, col, key)).collect();
        mean_ci(&xs)
    }

    /// Of method `m`'s runs evaluated in the act modes, how many had the
    /// mode of column `col` best, and how many there are.
    pub fn best_count(&self, m: Method, col: &str) -> (usize, usize) {
        let rated: Vec<&Run> = self.of(m).filter(|r| r.best_mode.is_some()).collect();
        let best = rated
            .iter()
            .filter(|r| r.best_mode.is_some_and(|b| column(&b) == col))
            .count();
        (best, rated.len())
    }

    /// A markdown table of the act modes: per method the mean return ±
    /// 95% CI over the seeds in each mode, with how many runs had that
    /// mode best; the softmax temperatures, and the leaves learned and
    /// frozen. Says so when no run was evaluated in the modes.
    pub fn modes_table(&self) -> String {
        let cols = self.mode_columns();
        let episodes = self
            .runs
            .iter()
            .find(|r| !r.modes.is_empty())
            .and_then(|r| r.greedy)
            .map_or(0, |g| g.episodes);
        let seeds = self
            .runs
            .iter()
            .map(|r| r.result.seed)
            .collect::<std::collections::BTreeSet<_>>();
        if cols.is_empty() {
            return "no run was evaluated in the act modes (recorded before them, or with them off)\n".into();
        }
        let mut s = format!(
            "the final policies frozen, {episodes} episodes per mode on the greedy evaluation's starts, {} seeds: \
             mean return ± 95% CI over the seeds, and in how many runs the mode had the highest mean return \
             (ties to the simpler mode: greedy, then epsilon-soft, then softmax); softmax at each run's temperature \
             in units of its Q-values ({})\n\n",
            seeds.len(),
            crate::modes::RULE
        );
        s.push_str("| method |");
        for c in &cols {
            s.push_str(&format!(" {c} |"));
        }
        s.push_str(" softmax tau | leaves / cells: learned / frozen |\n|---|");
        s.push_str(&"---|".repeat(cols.len() + 2));
        s.push('\n');
        for &m in &self.methods {
            s.push_str(&format!("| {} |", m.name().to_uppercase()));
            for c in &cols {
                let ret = self.mode_mean_ci(m, c, "mean_return");
                let (best, n) = self.best_count(m, c);
                if ret.0.is_nan() {
                    s.push_str(" - |");
                } else {
                    s.push_str(&format!(" {}, best {best}/{n} |", fmt_ci(ret, 3)));
                }
            }
            let tau = self.mean_ci(m, "softmax_tau");
            let tau = if tau.0.is_nan() { "-".into() } else { fmt_ci(tau, 4) };
            s.push_str(&format!(" {tau} | {} |\n", self.leaves(m)));
        }
        s
    }

    /// The summary as JSON: `{"methods": {"<m>": {"<figure>": {"mean", "ci95"}, ...,
    /// "wall_s": .., "modes": {"<mode>": {"mean_return": {"mean", "ci95"},
    /// "success_rate": .., "mean_length": .., "best", "runs"}}, "softmax_tau":
    /// {"mean", "ci95"}}}, "paired": {"<m>-sarsa": {"mean", "ci95", "ahead",
    /// "n"}}}`, the paired differences on the success rate while learning;
    /// `modes` and `softmax_tau` only where runs were evaluated in the act
    /// modes (`<mode>` as [`Comparison::mode_columns`] names it).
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
            let mut modes = serde_json::Map::new();
            for c in self.mode_columns() {
                let mut f = serde_json::Map::new();
                for key in MODE_FIGURES {
                    let (mean, ci) = self.mode_mean_ci(m, &c, key);
                    if !mean.is_nan() {
                        f.insert(key.into(), json!({"mean": num(mean), "ci95": num(ci)}));
                    }
                }
                if !f.is_empty() {
                    let (best, runs) = self.best_count(m, &c);
                    f.insert("best".into(), json!(best));
                    f.insert("runs".into(), json!(runs));
                    modes.insert(c, serde_json::Value::Object(f));
                }
            }
            if !modes.is_empty() {
                o.insert("modes".into(), serde_json::Value::Object(modes));
                let (mean, ci) = self.mean_ci(m, "softmax_tau");
                if !mean.is_nan() {
                    o.insert("softmax_tau".into(), json!({"mean": num(mean), "ci95": num(ci)}));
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
    pub fn plot(&self, path: &Path) -> Result<(), String> {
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

    /// The frozen greedy `figure` of every run against its size (leaves of
    /// a tree, visited cells of the flat table; log axis), one point per
    /// run in its method's colour, each method's means with 95% CI bars
    /// both ways, and `references` (trees known from elsewhere, say) as
    /// labelled markers of their own, or as labelled level lines for those
    /// without a size ([`reference_point`] measures one). Runs without a
    /// frozen evaluation have no point.
    pub fn plot_size_return(&self, path: &Path, references: &[Reference], figure: GreedyFigure) -> Result<(), String> {
        check_references(references, figure)?;
        let series: Vec<SizeSeries> = self
            .methods
            .iter()
            .map(|&m| {
                let points: Vec<(f64, f64)> = self
                    .of(m)
                    .filter_map(|r| figure_of(r, figure.key()).map(|y| (r.result.leaves as f64, y)))
                    .collect();
                let xs: Vec<f64> = points.iter().map(|p| p.0).collect();
                let ys: Vec<f64> = points.iter().map(|p| p.1).collect();
                SizeSeries {
                    method: m,
                    label: if m == Method::Sarsa {
                        "SARSA (visited cells)".into()
                    } else {
                        m.name().to_uppercase()
                    },
                    mean: (!points.is_empty()).then(|| [mean_ci(&xs), mean_ci(&ys)]),
                    points,
                }
            })
            .collect();
        let mut envs: Vec<&str> = Vec::new();
        for r in &self.runs {
            if !r.result.env.is_empty() && !envs.contains(&r.result.env.as_str()) {
                envs.push(&r.result.env);
            }
        }
        let task = if envs.is_empty() {
            "the task".to_string()
        } else {
            envs.join(", ")
        };
        let none = if series.iter().all(|s| s.points.is_empty()) {
            " (no run was evaluated frozen)"
        } else {
            ""
        };
        let caption = format!("{task}: frozen greedy {} against size{none}", figure.name());
        let y_desc = format!("frozen greedy {} (mean over its episodes)", figure.name());
        crate::plot::size_score(path, &caption, &y_desc, &series, references)
            .map_err(|e| format!("cannot draw {}: {e}", path.display()))
    }
}
