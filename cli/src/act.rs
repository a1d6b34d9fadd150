//! `utree act`: a saved policy's greedy action for every observation of a
//! text file, one observation per line.
//!
//! A line holds the features in the policy's order, separated by commas
//! and/or white space (CSV without a header, or `numpy.savetxt`'s output).
//! Blank lines and lines starting with `#` are skipped. The output has one
//! action index per observation line, in order, so that another program
//! (a Python test, a replay) can compare its own actions line by line.

use std::io::Read;
use std::path::Path;
use utree::policy::{Frozen, Policy};

/// The observations of `text`, one per non-blank, non-comment line, each
/// checked to hold `n` numbers. Errors name the line (1-based).
pub fn parse(text: &str, n: usize, names: &[String]) -> Result<Vec<(usize, Vec<f64>)>, String> {
    let mut rows = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let row = line
            .split(|c: char| c == ',' || c.is_whitespace())
            .filter(|v| !v.is_empty())
            .map(|v| {
                v.parse::<f64>()
                    .map_err(|_| format!("line {}: `{v}` is not a number", i + 1))
            })
            .collect::<Result<Vec<f64>, String>>()?;
        if row.len() != n {
            return Err(format!(
                "line {}: {} values, but the policy observes {n} features ({}), in that order",
                i + 1,
                row.len(),
                names.join(", ")
            ));
        }
        rows.push((i + 1, row));
    }
    Ok(rows)
}

/// The actions of `policy` for the observations in `obs` (a file, or
/// standard input for `-`), one per line.
pub fn act(policy: &Frozen, obs: &Path) -> Result<String, String> {
    let text = if obs.as_os_str() == "-" {
        let mut s = String::new();
        std::io::stdin()
            .read_to_string(&mut s)
            .map_err(|e| format!("cannot read standard input: {e}"))?;
        s
    } else {
        std::fs::read_to_string(obs).map_err(|e| format!("cannot read {}: {e}", obs.display()))?
    };
    let spec = policy.spec();
    let names: Vec<String> = spec.features.iter().map(|f| f.name.clone()).collect();
    let mut out = String::new();
    for (line, row) in parse(&text, spec.n_features(), &names)? {
        let a = policy.act(&row).map_err(|e| format!("line {line}: {e}"))?;
        out += &format!("{a}\n");
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::parse;

    #[test]
    fn lines_are_commas_or_spaces_and_comments_are_skipped() {
        let names = vec!["a".to_string(), "b".to_string()];
        let rows = parse("# a b\n1,2\n\n 3.5  -4e-1 \n5, 6\n", 2, &names).unwrap();
        let got: Vec<(usize, Vec<f64>)> = vec![(2, vec![1.0, 2.0]), (4, vec![3.5, -0.4]), (5, vec![5.0, 6.0])];
        assert_eq!(rows, got);
    }

    proptest::proptest! {
        /// Any text, numbers or not: rows of exactly `n` values, or an
        /// error naming a line; never a panic.
        #[test]
        fn any_text_parses_or_names_its_line(text in "[0-9eE+.,# \t\n-]{0,200}|\\PC{0,100}", n in 1usize..5) {
            let names: Vec<String> = (0..n).map(|i| format!("f{i}")).collect();
            match parse(&text, n, &names) {
                Ok(rows) => proptest::prop_assert!(rows.iter().all(|(line, r)| r.len() == n && *line >= 1)),
                Err(e) => proptest::prop_assert!(e.starts_with("line "), "{}", e),
            }
        }

        /// Numbers written one row per line read back exactly.
        #[test]
        fn rows_round_trip(rows in proptest::collection::vec(proptest::collection::vec(-1e300f64..1e300, 3), 0..20)) {
            let text: String = rows.iter().map(|r| format!("{:?}, {:?} {:?}\n", r[0], r[1], r[2])).collect();
            let names = vec!["a".to_string(), "b".to_string(), "c".to_string()];
            let got: Vec<Vec<f64>> = parse(&text, 3, &names).unwrap().into_iter().map(|(_, r)| r).collect();
            proptest::prop_assert_eq!(got, rows);
        }
    }

    #[test]
    fn a_bad_line_is_named() {
        let names = vec!["a".to_string(), "b".to_string()];
        let e = parse("1,2\n1,x\n", 2, &names).unwrap_err();
        assert_eq!(e, "line 2: `x` is not a number");
        let e = parse("1,2,3\n", 2, &names).unwrap_err();
        assert!(
            e.starts_with("line 1: 3 values, but the policy observes 2 features (a, b)"),
            "{e}"
        );
    }
}
