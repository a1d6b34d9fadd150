//! The anytime measurement of the grid football (`examples/anytime.rs`):
//! each run's checkpoints (CPU seconds, exact greedy moves, leaves), the
//! table of the seeds' means and medians per checkpoint, and the picture of
//! the greedy policy against learning time.

use crate::stats::mean_ci;
use plotters::prelude::*;
use utree::split::Method;
use utree_envs::grid::Opponents;

/// DQN (2x256 MLP, one CPU thread) on the same rules against the
/// midfielder, measured elsewhere: (CPU seconds, exact greedy moves).
pub const DQN_MIDFIELDER: [(f64, f64); 3] = [(360.0, 11.16), (480.0, 11.11), (2100.0, 11.056)];

/// One checkpoint of one run.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Point {
    /// The method's name.
    pub method: String,
    /// The run's seed.
    pub seed: u64,
    /// Episodes learned at this checkpoint.
    pub episodes: usize,
    /// CPU seconds spent learning so far.
    pub cpu_s: f64,
    /// Exact expected moves of the greedy policy.
    pub greedy_moves: f64,
    /// Leaves of the tree.
    pub leaves: usize,
}

/// The values of checkpoint `k` of method `m`, one per seed: CPU seconds,
/// exact greedy moves, leaves.
pub fn at_checkpoint(points: &[Point], m: Method, k: usize) -> Vec<&Point> {
    let mut seeds: Vec<u64> = points.iter().filter(|p| p.method == m.name()).map(|p| p.seed).collect();
    seeds.sort_unstable();
    seeds.dedup();
    seeds
        .iter()
        .filter_map(|&s| points.iter().filter(|p| p.method == m.name() && p.seed == s).nth(k))
        .collect()
}

/// The median (NaN for none).
pub fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    match v.len() {
        0 => f64::NAN,
        n if n % 2 == 1 => v[n / 2],
        n => (v[n / 2 - 1] + v[n / 2]) / 2.0,
    }
}

/// Mean CPU seconds, mean ± 95% CI and median of the greedy moves, mean
/// leaves at checkpoint `k` of method `m`.
pub fn per_checkpoint(points: &[Point], m: Method, k: usize) -> (f64, (f64, f64), f64, f64) {
    let at = at_checkpoint(points, m, k);
    let moves: Vec<f64> = at.iter().map(|p| p.greedy_moves).collect();
    let cpu = mean_ci(&at.iter().map(|p| p.cpu_s).collect::<Vec<_>>()).0;
    let leaves = mean_ci(&at.iter().map(|p| p.leaves as f64).collect::<Vec<_>>()).0;
    (cpu, mean_ci(&moves), median(moves), leaves)
}

/// The markdown table: per method and checkpoint, CPU seconds, moves, leaves.
pub fn table(methods: &[Method], points: &[Point], every: usize, chunks: usize) -> String {
    let mut s =
        String::from("| method | episodes | CPU s (mean) | exact greedy moves, mean ± 95% CI | median | leaves |\n|---|---|---|---|---|---|\n");
    for &m in methods {
        for k in 0..chunks {
            let (cpu, (mv, ci), med, leaves) = per_checkpoint(points, m, k);
            s += &format!(
                "| {m} | {} | {cpu:.2} | {mv:.3} ± {ci:.3} | {med:.3} | {leaves:.0} |\n",
                (k + 1) * every
            );
        }
    }
    s
}

/// The picture: each seed's greedy moves against CPU seconds, the medians, DQN's and the optimum's marks.
pub fn plot(
    path: &std::path::Path,
    kind: Opponents,
    methods: &[Method],
    points: &[Point],
    chunks: usize,
) -> Result<(), Box<dyn std::error::Error>> {
    let root = SVGBackend::new(path, (760, 480)).into_drawing_area();
    root.fill(&WHITE)?;
    let xmax = points.iter().map(|p| p.cpu_s).fold(1.0, f64::max).max(2500.0);
    let ymin = points
        .iter()
        .map(|p| p.greedy_moves)
        .fold(f64::INFINITY, f64::min)
        .min(10.8);
    let ymax = 14.0;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!("grid football vs {kind}: greedy policy against learning time"),
            ("sans-serif", 18),
        )
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(56)
        .build_cartesian_2d((0.5f64..xmax).log_scale(), ymin..ymax)?;
    chart
        .configure_mesh()
        .x_desc("CPU seconds spent learning (one core, log scale)")
        .y_desc("exact expected moves of the greedy policy")
        .draw()?;
    let colours = [BLUE, RED, GREEN, MAGENTA];
    for (i, &m) in methods.iter().enumerate() {
        let c = colours[i % colours.len()];
        let mut seeds: Vec<u64> = points.iter().filter(|p| p.method == m.name()).map(|p| p.seed).collect();
        seeds.sort_unstable();
        seeds.dedup();
        for s in seeds {
            let run: Vec<(f64, f64)> = points
                .iter()
                .filter(|p| p.method == m.name() && p.seed == s)
                .map(|p| (p.cpu_s, p.greedy_moves.min(ymax)))
                .collect();
            chart.draw_series(LineSeries::new(run, c.mix(0.25)))?;
        }
        let line: Vec<(f64, f64)> = (0..chunks)
            .map(|k| {
                let (cpu, _, med, _) = per_checkpoint(points, m, k);
                (cpu, med.min(ymax))
            })
            .filter(|p| p.0.is_finite() && p.1.is_finite())
            .collect();
        chart
            .draw_series(LineSeries::new(line.clone(), c.stroke_width(2)))?
            .label(format!("{m}: median of the seeds (thin: each seed)"))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2)));
        chart.draw_series(line.iter().map(|&p| Circle::new(p, 3, c.filled())))?;
    }
    if kind == Opponents::Midfielder {
        let dqn = DQN_MIDFIELDER.to_vec();
        chart
            .draw_series(LineSeries::new(dqn.clone(), BLACK.stroke_width(1)))?
            .label("DQN 2x256 MLP, one CPU thread (measured elsewhere, same rules)")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], BLACK));
        chart.draw_series(dqn.iter().map(|&p| TriangleMarker::new(p, 5, BLACK.filled())))?;
        let opt = 10.938;
        chart
            .draw_series(LineSeries::new(vec![(0.5, opt), (xmax, opt)], BLACK.mix(0.4)))?
            .label("exact optimum (greedy, 10.938)")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], BLACK.mix(0.4)));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()?;
    root.present()?;
    Ok(())
}
