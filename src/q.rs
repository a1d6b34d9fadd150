//! Q-row helpers: the greedy action and the largest value of a row of
//! Q-values (one row per abstract state: a leaf of a tree, a cell of a table).

use crate::rng::Rng;
use crate::rng::RngExt;

/// Index of the largest value; ties go to the lowest index. Total: an
/// empty slice gives 0, and a NaN never wins a comparison (a later NaN is
/// skipped; a slice of NaNs gives 0).
#[inline]
pub fn argmax(q: &[f64]) -> usize {
    let Some(&first) = q.first() else {
        return 0;
    };
    let mut best = 0;
    let mut bv = first;
    for (i, &v) in q.iter().enumerate().skip(1) {
        if v > bv {
            bv = v;
            best = i;
        }
    }
    best
}

/// Largest value of a slice (`-inf` for an empty one; NaNs are skipped).
#[inline]
pub fn max_value(q: &[f64]) -> f64 {
    let mut m = f64::NEG_INFINITY;
    for &v in q {
        if v > m {
            m = v;
        }
    }
    m
}

/// Greedy action with ties broken uniformly at random. Total: an empty
/// slice, or one with no largest value (all NaN), gives [`argmax`]'s
/// answer without a draw.
#[inline]
pub fn greedy_random_ties(q: &[f64], rng: &mut Rng) -> usize {
    let best = max_value(q);
    let ties = q.iter().filter(|&&v| v == best).count();
    if ties <= 1 {
        return argmax(q);
    }
    let mut k = rng.random_range(0..ties);
    for (i, &v) in q.iter().enumerate() {
        if v == best {
            if k == 0 {
                return i;
            }
            k -= 1;
        }
    }
    argmax(q)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::rng_from_seed;

    #[test]
    fn the_helpers_are_total() {
        let mut rng = rng_from_seed(1);
        assert_eq!(argmax(&[]), 0);
        assert_eq!(argmax(&[f64::NAN, f64::NAN]), 0);
        assert_eq!(argmax(&[1.0, f64::NAN, 0.5]), 0);
        assert_eq!(max_value(&[]), f64::NEG_INFINITY);
        assert_eq!(greedy_random_ties(&[], &mut rng), 0);
        assert_eq!(greedy_random_ties(&[f64::NAN, f64::NAN], &mut rng), 0);
        assert_eq!(argmax(&[1.0, 3.0, 3.0]), 1);
    }
}
