//! SMDP updates on abstract states: an extension beyond the paper (which
//! updates every step, the default everywhere).
//!
//! A leaf of a tree (or a cell of a binned table) is one state of the
//! learner, but a continuous task's control step is often short against its
//! size: most steps stay in the leaf. One-step SARSA then bootstraps a leaf
//! from itself, and its fixed point shrinks the differences between actions
//! by the chance of leaving the leaf in one step:
//! `Q(l,a) - Q(l,b) = gamma (1 - p) (V_out(a) - V_out(b))` for a stay
//! probability `p`. The greedy policy on abstract states holds its action
//! as long as it stays in a leaf anyway, so the learner can treat that run
//! as one decision of a semi-MDP: a **segment** is a maximal run of steps
//! with the same (state, action); its value is updated once, when the state
//! or the action changes (or the episode ends), towards
//! `r_0 + gamma r_1 + ... + gamma^(k-1) r_(k-1) + gamma^k Q(s', a')`
//! (SMDP Q-learning, Bradtke & Duff 1995; Sutton, Precup & Singh 1999, in
//! its SARSA form). The action gap then is the whole difference of the exit
//! values. Nothing is updated inside a segment, so the greedy action stays
//! the same there; an exploratory action ends the segment.

/// The reward and discount accumulated by the current segment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Segment {
    ret: f64,
    discount: f64,
}

impl Default for Segment {
    fn default() -> Self {
        Segment {
            ret: 0.0,
            discount: 1.0,
        }
    }
}

impl Segment {
    /// Add one step's reward.
    #[inline]
    pub(crate) fn push(&mut self, reward: f64, gamma: f64) {
        self.ret += self.discount * reward;
        self.discount *= gamma;
    }

    /// End the segment: its discounted return and `gamma^k` for its `k`
    /// steps. The next segment starts empty.
    #[inline]
    pub(crate) fn take(&mut self) -> (f64, f64) {
        let out = (self.ret, self.discount);
        *self = Segment::default();
        out
    }
}

/// The TD target and the discount to the bootstrap of one step of a
/// learner: `None` while a segment goes on (SMDP updates), else the target
/// `ret + discount * next_q` (`next_q` is 0 at a terminal step).
#[inline]
pub(crate) fn td_target(
    smdp: Option<&mut Segment>,
    reward: f64,
    gamma: f64,
    next_q: f64,
    segment_goes_on: bool,
) -> Option<(f64, f64)> {
    match smdp {
        None => Some((reward + gamma * next_q, gamma)),
        Some(seg) => {
            seg.push(reward, gamma);
            if segment_goes_on {
                None
            } else {
                let (ret, discount) = seg.take();
                Some((ret + discount * next_q, discount))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_segment_is_the_discounted_return_of_its_steps() {
        let mut s = Segment::default();
        assert_eq!(td_target(Some(&mut s), -0.01, 0.5, 9.0, true), None);
        assert_eq!(td_target(Some(&mut s), -0.01, 0.5, 9.0, true), None);
        let (t, d) = td_target(Some(&mut s), 1.0, 0.5, 2.0, false).unwrap();
        assert!((t - (-0.01 - 0.005 + 0.25 + 0.125 * 2.0)).abs() < 1e-12);
        assert_eq!(d, 0.125);
        // The next segment starts empty.
        assert_eq!(td_target(Some(&mut s), 1.0, 0.5, 4.0, false), Some((3.0, 0.5)));
    }

    #[test]
    fn without_segments_every_step_is_a_one_step_target() {
        assert_eq!(td_target(None, 1.0, 0.5, 4.0, true), Some((3.0, 0.5)));
    }
}
