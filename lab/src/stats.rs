//! Statistics of repeated runs: means, 95% confidence intervals from
//! Student's t, and paired differences by seed.

use statrs::distribution::{ContinuousCDF, StudentsT};

/// Two-sided 95% Student t quantile for `df` degrees of freedom (NaN for 0),
/// rounded to three decimals as printed t tables give it, so that the
/// intervals of tables made with such a table read the same.
pub fn t95(df: usize) -> f64 {
    if df == 0 {
        return f64::NAN;
    }
    StudentsT::new(0.0, 1.0, df as f64)
        .map(|t| (t.inverse_cdf(0.975) * 1000.0).round() / 1000.0)
        .unwrap_or(f64::NAN)
}

/// Mean and 95% confidence half-width (NaN half-width for fewer than two
/// values; NaN mean for none).
pub fn mean_ci(xs: &[f64]) -> (f64, f64) {
    let n = xs.len();
    if n == 0 {
        return (f64::NAN, f64::NAN);
    }
    let m = xs.iter().sum::<f64>() / n as f64;
    if n == 1 {
        return (m, f64::NAN);
    }
    let var = xs.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1) as f64;
    (m, t95(n - 1) * (var / n as f64).sqrt())
}

/// `mean ± ci` with `digits` decimals (the mean alone when the half-width
/// is NaN).
pub fn fmt_ci((m, c): (f64, f64), digits: usize) -> String {
    if c.is_nan() {
        format!("{m:.digits$}")
    } else {
        format!("{m:.digits$} ± {c:.digits$}")
    }
}

/// The difference `a - b` of two methods run on the same seeds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Paired {
    /// Mean difference.
    pub mean: f64,
    /// 95% confidence half-width of the mean difference.
    pub ci: f64,
    /// Seeds on which `a` is ahead (`a > b`, or `a < b` when lower is better).
    pub ahead: usize,
    /// Seeds present in both.
    pub n: usize,
}

impl std::fmt::Display for Paired {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} (ahead on {} of {})",
            fmt_ci((self.mean, self.ci), 3),
            self.ahead,
            self.n
        )
    }
}

/// Paired differences of `(seed, value)` lists: the seeds found in both,
/// `a - b` on each. `higher_is_better` says which way counts as ahead.
pub fn paired(a: &[(u64, f64)], b: &[(u64, f64)], higher_is_better: bool) -> Paired {
    let d: Vec<f64> = a
        .iter()
        .filter_map(|&(s, x)| b.iter().find(|&&(t, _)| t == s).map(|&(_, y)| x - y))
        .collect();
    let (mean, ci) = mean_ci(&d);
    let ahead = d
        .iter()
        .filter(|&&x| if higher_is_better { x > 0.0 } else { x < 0.0 })
        .count();
    Paired {
        mean,
        ci,
        ahead,
        n: d.len(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The quantiles are those of the printed three-decimal table of
    /// Student's t (two-sided 95%) for 1-30 degrees of freedom.
    #[test]
    fn t_quantiles_match_the_printed_table() {
        const T: [f64; 30] = [
            12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160, 2.145, 2.131,
            2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048, 2.045, 2.042,
        ];
        for (i, &t) in T.iter().enumerate() {
            assert_eq!(t95(i + 1), t, "df {}", i + 1);
        }
        assert!(t95(0).is_nan());
        assert_eq!(t95(1000), 1.962);
    }

    #[test]
    fn mean_ci_and_paired_differences() {
        let (m, c) = mean_ci(&[1.0, 2.0, 3.0]);
        assert_eq!(m, 2.0);
        assert!((c - 4.303 / 3f64.sqrt()).abs() < 1e-3);
        assert!(mean_ci(&[5.0]).1.is_nan());
        assert_eq!(fmt_ci((1.0, f64::NAN), 2), "1.00");
        assert_eq!(fmt_ci((1.0, 0.5), 1), "1.0 ± 0.5");
        let p = paired(&[(1, 0.9), (2, 0.8), (3, 0.5)], &[(2, 0.7), (1, 0.6), (4, 0.1)], true);
        assert_eq!((p.n, p.ahead), (2, 2));
        assert!((p.mean - 0.2).abs() < 1e-12);
    }
}
