//! Q-row helpers: the greedy action and the largest value of a row of
//! Q-values (one row per abstract state: a leaf of a tree, a cell of a table).

use crate::rng::Rng;
use crate::rng::RngExt;

/// Index of the largest value; ties go to the lowest index.
#[inline]
pub fn argmax(q: &[f64]) -> usize {
    let mut best = 0;
    let mut bv = q[0];
    for (i, &v) in q.iter().enumerate().skip(1) {
        if v > bv {
            bv = v;
            best = i;
        }
    }
    best
}

/// Largest value of a non-empty slice.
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

/// Greedy action with ties broken uniformly at random.
#[inline]
pub fn greedy_random_ties(q: &[f64], rng: &mut Rng) -> usize {
    let best = max_value(q);
    let ties = q.iter().filter(|&&v| v == best).count();
    if ties == 1 {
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
    unreachable!("a maximal value exists")
}
