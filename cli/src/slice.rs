//! The picture of a policy: its action over a 2-D slice of the observation
//! space (two chosen features on the axes, the others fixed), drawn as an
//! SVG of coloured cells with a legend of the actions.

use plotters::prelude::*;
use std::path::Path;
use utree::env::{EnvSpec, FeatureKind};
use utree::policy::Policy;

/// Colours of the actions, by index (repeated past the tenth).
const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// A slice: two axes and a base observation for the other features.
pub struct Slice {
    xi: usize,
    yi: usize,
    xs: Vec<f64>,
    ys: Vec<f64>,
    base: Vec<f64>,
    labels: (String, String),
    fixed: String,
}

fn feature(spec: &EnvSpec, name: &str) -> Result<usize, String> {
    spec.feature_index(name).ok_or_else(|| {
        let names: Vec<&str> = spec.features.iter().map(|f| f.name.as_str()).collect();
        format!("no feature `{name}`; the features are {}", names.join(", "))
    })
}

/// The values an axis takes: each integer of a small discrete range, else
/// `n` cell centres over the range.
fn axis(kind: FeatureKind, n: usize) -> Vec<f64> {
    let (lo, hi, discrete) = match kind {
        FeatureKind::Discrete { min, max } => (min as f64, max as f64, true),
        FeatureKind::Continuous { low, high } => (low, high, false),
    };
    if discrete && hi - lo < n as f64 {
        return (0..=(hi - lo) as usize).map(|i| lo + i as f64).collect();
    }
    let v: Vec<f64> = (0..n).map(|i| lo + (hi - lo) * (i as f64 + 0.5) / n as f64).collect();
    if discrete {
        v.into_iter().map(f64::round).collect()
    } else {
        v
    }
}

fn middle(kind: FeatureKind) -> f64 {
    match kind {
        FeatureKind::Discrete { min, max } => ((min as f64 + max as f64) / 2.0).floor(),
        FeatureKind::Continuous { low, high } => (low + high) / 2.0,
    }
}

impl Slice {
    /// The slice of `spec` over features `x` and `y`, the others at their
    /// range's middle unless fixed by `at` (`name=value`), `n` cells per
    /// continuous axis.
    pub fn new(spec: &EnvSpec, x: &str, y: &str, at: &[String], n: usize) -> Result<Self, String> {
        let (xi, yi) = (feature(spec, x)?, feature(spec, y)?);
        if xi == yi {
            return Err(format!("--x and --y are both `{x}`; choose two different features"));
        }
        let mut base: Vec<f64> = spec.features.iter().map(|f| middle(f.kind)).collect();
        for a in at {
            let (name, value) = a
                .split_once('=')
                .ok_or_else(|| format!("--at `{a}`: write it as name=value"))?;
            let i = feature(spec, name.trim())?;
            if i == xi || i == yi {
                return Err(format!("--at `{a}`: `{name}` is on an axis already"));
            }
            let v: f64 = value
                .trim()
                .parse()
                .map_err(|_| format!("--at `{a}`: `{value}` is not a number"))?;
            let f = &spec.features[i];
            let ok = match f.kind {
                FeatureKind::Discrete { min, max } => v.fract() == 0.0 && (min as f64..=max as f64).contains(&v),
                FeatureKind::Continuous { .. } => v.is_finite(),
            };
            if !ok {
                return Err(format!(
                    "--at `{a}`: {v} is not a value of `{}` (an integer in its range for a discrete feature, a finite number otherwise)",
                    f.name
                ));
            }
            base[i] = v;
        }
        let fixed = spec
            .features
            .iter()
            .enumerate()
            .filter(|&(i, _)| i != xi && i != yi)
            .map(|(i, f)| format!("{} = {}", f.name, utree::tree::export::fmt_num(base[i])))
            .collect::<Vec<_>>()
            .join(", ");
        Ok(Slice {
            xi,
            yi,
            xs: axis(spec.features[xi].kind, n),
            ys: axis(spec.features[yi].kind, n),
            base,
            labels: (spec.features[xi].label(), spec.features[yi].label()),
            fixed,
        })
    }

    /// The action of every cell, row by row (y outer).
    fn actions(&self, policy: &dyn Policy) -> Result<Vec<usize>, String> {
        let mut o = self.base.clone();
        let mut out = Vec::with_capacity(self.xs.len() * self.ys.len());
        for &y in &self.ys {
            for &x in &self.xs {
                o[self.xi] = x;
                o[self.yi] = y;
                out.push(policy.act(&o).map_err(|e| e.to_string())?);
            }
        }
        Ok(out)
    }

    /// Half the spacing of an axis (cells are centred on the values).
    fn half(v: &[f64]) -> f64 {
        if v.len() > 1 {
            (v[1] - v[0]) / 2.0
        } else {
            0.5
        }
    }

    /// Draw the slice of `policy` into the SVG `out`.
    pub fn draw(&self, policy: &dyn Policy, out: &Path, title: &str) -> Result<(), String> {
        let acts = self.actions(policy)?;
        let names = &policy.spec().actions;
        let (hx, hy) = (Self::half(&self.xs), Self::half(&self.ys));
        let xr = (self.xs[0] - hx)..(self.xs[self.xs.len() - 1] + hx);
        let yr = (self.ys[0] - hy)..(self.ys[self.ys.len() - 1] + hy);
        let err = |e: &dyn std::fmt::Display| format!("cannot draw {}: {e}", out.display());
        let root = SVGBackend::new(out, (820, 720)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(&e))?;
        let (plot, legend) = root.split_horizontally(640);
        let mut chart = ChartBuilder::on(&plot)
            .caption(format!("greedy action: {title}"), ("sans-serif", 15))
            .margin(10)
            .x_label_area_size(46)
            .y_label_area_size(56)
            .build_cartesian_2d(xr, yr)
            .map_err(|e| err(&e))?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(self.labels.0.as_str())
            .y_desc(self.labels.1.as_str())
            .draw()
            .map_err(|e| err(&e))?;
        let nx = self.xs.len();
        chart
            .draw_series(acts.iter().enumerate().map(|(k, &a)| {
                let (x, y) = (self.xs[k % nx], self.ys[k / nx]);
                Rectangle::new([(x - hx, y - hy), (x + hx, y + hy)], PALETTE[a % 10].filled())
            }))
            .map_err(|e| err(&e))?;
        let mut seen: Vec<usize> = acts.clone();
        seen.sort_unstable();
        seen.dedup();
        for (row, &a) in seen.iter().enumerate() {
            let y = 40 + 24 * row as i32;
            legend
                .draw(&Rectangle::new([(10, y), (26, y + 16)], PALETTE[a % 10].filled()))
                .map_err(|e| err(&e))?;
            legend
                .draw(&Text::new(names[a].clone(), (32, y + 2), ("sans-serif", 14)))
                .map_err(|e| err(&e))?;
        }
        let fixed = if self.fixed.is_empty() {
            "-".to_string()
        } else {
            self.fixed.clone()
        };
        for (i, line) in std::iter::once("others fixed:".to_string())
            .chain(fixed.split(", ").map(str::to_string))
            .enumerate()
        {
            let y = 60 + 24 * seen.len() as i32 + 18 * i as i32;
            legend
                .draw(&Text::new(line, (10, y), ("sans-serif", 12)))
                .map_err(|e| err(&e))?;
        }
        root.present().map_err(|e| err(&e))
    }
}
