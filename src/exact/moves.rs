//! Exact expected episode lengths of a [`Rule`] on an enumerated [`Mdp`].

use super::{ExpectedMoves, Mdp, Rule};

impl<S: Copy> Mdp<S> {
    /// Weight of action `a` in state `s` under `policy`.
    #[inline]
    fn weight(rule: &Rule, s: usize, a: usize, na: usize) -> f64 {
        match rule {
            Rule::Deterministic(act) => (act[s] as usize == a) as u8 as f64,
            Rule::EpsilonGreedy { greedy, epsilon } => {
                epsilon / na as f64 + if greedy[s] as usize == a { 1.0 - epsilon } else { 0.0 }
            }
        }
    }

    /// Call `f(t, p)` for every successor `t` of state `s` under `policy`,
    /// with its probability `p` (action weight times outcome probability).
    #[inline]
    fn each_successor(&self, rule: &Rule, s: usize, mut f: impl FnMut(usize, f64)) {
        let na = self.n_actions;
        for a in 0..na {
            let w = Self::weight(rule, s, a, na);
            if w == 0.0 {
                continue;
            }
            let k = s * na + a;
            for j in self.row[k] as usize..self.row[k + 1] as usize {
                f(self.next[j] as usize, w * self.prob[j] as f64);
            }
        }
    }

    /// The states reachable from the start distribution under `policy`.
    fn reachable_under(&self, rule: &Rule) -> Vec<bool> {
        let mut seen = vec![false; self.n_states()];
        let mut stack: Vec<u32> = self.start.iter().map(|&(s, _)| s).collect();
        for &s in &stack {
            seen[s as usize] = true;
        }
        while let Some(s) = stack.pop() {
            self.each_successor(rule, s as usize, |n, _| {
                if !seen[n] {
                    seen[n] = true;
                    stack.push(n as u32);
                }
            });
        }
        seen
    }

    /// Call `f(s, t, p)` for every transition `s -> t` of probability `p`
    /// (action weight times outcome probability) that `policy` takes from a
    /// state `s` with `from[s]`.
    fn for_each_edge(&self, rule: &Rule, from: &[bool], mut f: impl FnMut(usize, usize, f64)) {
        for s in (0..self.n_states()).filter(|&s| from[s]) {
            self.each_successor(rule, s, |t, p| f(s, t, p));
        }
    }

    /// The transitions of `policy` out of `states`, row `i` for `states[i]`.
    fn forward<P: Prob>(&self, rule: &Rule, states: &[u32]) -> Rows<P> {
        let mut off: Vec<u64> = Vec::with_capacity(states.len() + 1);
        let (mut to, mut prob) = (Vec::new(), Vec::new());
        off.push(0);
        for &s in states {
            self.each_successor(rule, s as usize, |t, p| {
                to.push(t as u32);
                prob.push(P::from_f64(p));
            });
            off.push(to.len() as u64);
        }
        Rows { off, state: to, prob }
    }

    /// The transitions of `policy` among the states with `keep`, reversed
    /// into compressed rows: for each state its predecessors and the
    /// transition probabilities.
    fn reversed<P: Prob>(&self, rule: &Rule, keep: &[bool]) -> Rows<P> {
        let n = self.n_states();
        let mut off = vec![0u64; n + 1];
        self.for_each_edge(rule, keep, |_, t, _| {
            if keep[t] {
                off[t + 1] += 1
            }
        });
        for t in 0..n {
            off[t + 1] += off[t];
        }
        let mut fill = off.clone();
        let mut pred = vec![0u32; off[n] as usize];
        let mut prob = vec![P::from_f64(0.0); off[n] as usize];
        self.for_each_edge(rule, keep, |s, t, p| {
            if keep[t] {
                pred[fill[t] as usize] = s as u32;
                prob[fill[t] as usize] = P::from_f64(p);
                fill[t] += 1;
            }
        });
        Rows { off, state: pred, prob }
    }

    /// The states (among those `policy` reaches) from which it can end the
    /// episode: a breadth-first search back from the states where it can
    /// end. The other reached states are *doomed*: every episode that
    /// enters one runs to the cap. `rev` is the policy's graph over
    /// `reach`, reversed.
    fn live_states<P: Prob>(&self, rule: &Rule, reach: &[bool], rev: &Rows<P>) -> Vec<bool> {
        let (n, na) = (self.n_states(), self.n_actions);
        let mut live = vec![false; n];
        let mut queue: Vec<u32> = Vec::new();
        for s in (0..n).filter(|&s| reach[s]) {
            let ends = self.ends.row(s);
            if (0..na).any(|a| ends[a] && Self::weight(rule, s, a, na) > 0.0) {
                live[s] = true;
                queue.push(s as u32);
            }
        }
        let mut i = 0;
        while i < queue.len() {
            for &p in rev.of(queue[i] as usize).0 {
                if !live[p as usize] {
                    live[p as usize] = true;
                    queue.push(p);
                }
            }
            i += 1;
        }
        live
    }

    /// Exact expected number of moves of `policy` from the start
    /// distribution, episodes cut at `cap` moves.
    ///
    /// An episode that enters a *doomed* state (one from which the policy
    /// can never end it) runs to the cap, so `E[min(T, cap)] = cap *
    /// P(doomed) + E[T; ends] - E[(T - cap)^+; ends]`. The first two terms
    /// solve linear equations over the states that can still end, by
    /// Gauss-Seidel sweeps in state-code order. The last term, the moves the
    /// cap cuts from episodes that end after it, is bounded from the fourth
    /// moment of the time `tau` to leave those states (solved alongside):
    /// from any state `P(tau > m) <= K4 / m^4` with `K4 = max_s
    /// E_s[tau^4]`, so by the Markov property `P(tau > j m) <= (K4 /
    /// m^4)^j`, summed over `t >= cap` ([`ExpectedMoves::tail_bound`]).
    ///
    /// When that bound exceeds `1e-6` moves (some state needs hundreds of
    /// moves to end), or the sweeps would take longer than `cap / 4` to
    /// converge (judged from their rate), the state distribution is
    /// propagated over the `cap` steps instead, which is exact for the
    /// capped episodes (see [`ExpectedMoves::capped_fraction`]).
    pub fn expected_moves(&self, rule: &Rule, cap: usize) -> ExpectedMoves {
        // A deterministic policy's transition probabilities are the model's
        // (`f32`), so they are kept as `f32`, exactly: a third less memory
        // to stream per sweep; an epsilon-greedy policy weighs them (`f64`).
        match rule {
            Rule::Deterministic(_) => self.expected_moves_in::<f32>(rule, cap),
            Rule::EpsilonGreedy { .. } => self.expected_moves_in::<f64>(rule, cap),
        }
    }

    /// [`expected_moves`](Self::expected_moves) with the policy's transition
    /// probabilities stored as `P`.
    fn expected_moves_in<P: Prob>(&self, rule: &Rule, cap: usize) -> ExpectedMoves {
        let n = self.n_states();
        let reach = self.reachable_under(rule);
        let rev = self.reversed::<P>(rule, &reach);
        let live = self.live_states(rule, &reach, &rev);
        let c = cap as f64;
        // Per state: [P(doomed), E[T; ends], E[tau], E[tau^2], E[tau^3],
        // E[tau^4]]; doomed states stay at [1, 0, 0, 0, 0, 0].
        let mut x = vec![[0.0f64; 6]; n];
        for s in (0..n).filter(|&s| reach[s] && !live[s]) {
            x[s][0] = 1.0;
        }
        let states: Vec<u32> = (0..n as u32).filter(|&s| live[s as usize]).collect();
        // A deterministic policy's transitions out of the live states, in
        // sweep order: each sweep then streams them instead of picking each
        // state's action slice out of the whole model. (An epsilon-greedy
        // policy uses every action's outcomes, which the model already
        // stores state by state.)
        let forward = matches!(rule, Rule::Deterministic(_)).then(|| self.forward::<P>(rule, &states));
        let budget = (cap / 4).max(50);
        let (mut solved, mut earlier) = (None, f64::NAN);
        for sweep in 0..budget {
            let (mut delta, mut delta4, mut top) = (0.0f64, 0.0f64, 0.0f64);
            for (i, &s) in states.iter().enumerate() {
                let s = s as usize;
                let mut e = [0.0f64; 6];
                let mut add = |t: usize, p: f64| {
                    for (ei, yi) in e.iter_mut().zip(&x[t]) {
                        *ei += p * yi;
                    }
                };
                match &forward {
                    Some(fw) => {
                        let (to, pr) = fw.of(i);
                        for (&t, &p) in to.iter().zip(pr) {
                            add(t as usize, p.get());
                        }
                    }
                    None => self.each_successor(rule, s, add),
                }
                // One move, then T' (tau') more: E[(1 + T')^k] expands
                // binomially; the episodes that end from here carry
                // probability 1 - h.
                let h = e[0].min(1.0);
                let nx = [
                    h,
                    (1.0 - h) + e[1],
                    1.0 + e[2],
                    1.0 + 2.0 * e[2] + e[3],
                    1.0 + 3.0 * e[2] + 3.0 * e[3] + e[4],
                    1.0 + 4.0 * e[2] + 6.0 * e[3] + 4.0 * e[4] + e[5],
                ];
                let m = c * nx[0] + nx[1];
                delta = delta.max((m - (c * x[s][0] + x[s][1])).abs());
                delta4 = delta4.max((nx[5] - x[s][5]).abs() / nx[5]);
                top = top.max(nx[5]);
                x[s] = nx;
            }
            let tol = 1e-12 * c;
            if !delta.is_finite() || !delta4.is_finite() {
                break;
            }
            if delta < tol && delta4 < 1e-6 {
                solved = Some((sweep + 1, top));
                break;
            }
            // Every 10 sweeps: give up when the observed rate of
            // convergence would not reach the tolerance within the budget.
            if sweep % 10 == 9 {
                if earlier.is_finite() && delta < earlier {
                    let rate = (delta / earlier).powf(0.1);
                    let needed = (tol / delta).ln() / rate.ln();
                    if (sweep + 1) as f64 + needed > budget as f64 {
                        break;
                    }
                }
                earlier = delta;
            }
        }
        let at_start = |i: usize| -> f64 { self.start.iter().map(|&(s, p)| p * x[s as usize][i]).sum() };
        if let Some((sweeps, k4)) = solved {
            let tail_bound = tail_bound(k4, cap);
            if tail_bound <= 1e-6 {
                let never_ends = at_start(0);
                return ExpectedMoves {
                    moves: c * never_ends + at_start(1),
                    never_ends,
                    capped_fraction: None,
                    tail_bound,
                    sweeps,
                };
            }
        }
        drop(forward);
        self.propagate(rule, cap, &reach, &live, &rev, states)
    }

    /// `E[min(T, cap)] = sum_{t < cap} P(T > t)` by propagating the state
    /// distribution over the live states (pulling each state's mass from its
    /// predecessors in `rev`, the reversed graph over the reached states;
    /// doomed predecessors hold no mass; `states` are the live states).
    /// Mass that enters a doomed state runs to the cap and is counted at
    /// once; propagation stops early once the live mass `L_t` can add less
    /// than `1e-12` moves (`L_t (cap - t)`).
    fn propagate<P: Prob>(
        &self,
        rule: &Rule,
        cap: usize,
        reach: &[bool],
        live: &[bool],
        rev: &Rows<P>,
        states: Vec<u32>,
    ) -> ExpectedMoves {
        let n = self.n_states();
        let doomed = |s: usize| reach[s] && !live[s];
        // The probability of entering a doomed state from each live state.
        let mut to_doom = vec![0.0f64; n];
        self.for_each_edge(rule, live, |s, t, p| {
            if doomed(t) {
                to_doom[s] += p
            }
        });
        let (mut d, mut nd) = (vec![0.0f64; n], vec![0.0f64; n]);
        let (mut moves, mut stuck) = (0.0f64, 0.0f64);
        for &(s, p) in &self.start {
            if doomed(s as usize) {
                moves += p * cap as f64;
                stuck += p;
            } else {
                d[s as usize] += p;
            }
        }
        let mut mass: f64 = states.iter().map(|&s| d[s as usize]).sum();
        let mut t = 0;
        while t < cap && mass * (cap - t) as f64 >= 1e-12 {
            moves += mass;
            let (mut entering, mut next_mass) = (0.0, 0.0);
            for &s in &states {
                let s = s as usize;
                entering += d[s] * to_doom[s];
                let (pred, prob) = rev.of(s);
                let v: f64 = pred.iter().zip(prob).map(|(&q, &p)| p.get() * d[q as usize]).sum();
                nd[s] = v;
                next_mass += v;
            }
            std::mem::swap(&mut d, &mut nd);
            t += 1;
            // Entered a doomed state after `t` moves: `cap - t` more.
            moves += entering * (cap - t) as f64;
            stuck += entering;
            mass = next_mass;
        }
        let never_ends = stuck;
        ExpectedMoves {
            moves,
            never_ends,
            capped_fraction: Some(stuck + if t >= cap { mass } else { 0.0 }),
            tail_bound: 0.0,
            sweeps: t,
        }
    }
}

/// How a policy's transition probabilities are stored: `f32` when they are
/// the model's own (exact), `f64` when they are weighted.
trait Prob: Copy + Send + Sync {
    fn from_f64(p: f64) -> Self;
    fn get(self) -> f64;
}

impl Prob for f32 {
    #[inline]
    fn from_f64(p: f64) -> Self {
        debug_assert_eq!(p as f32 as f64, p, "probability {p} is not an f32");
        p as f32
    }
    #[inline]
    fn get(self) -> f64 {
        self as f64
    }
}

impl Prob for f64 {
    #[inline]
    fn from_f64(p: f64) -> Self {
        p
    }
    #[inline]
    fn get(self) -> f64 {
        self
    }
}

/// A policy's transition graph in compressed rows: row `t` lists states
/// and transition probabilities (the predecessors of `t` for the reversed
/// graph, the successors of the `t`-th swept state for the forward one).
struct Rows<P> {
    off: Vec<u64>,
    /// The rows' states (predecessors or successors), row after row.
    state: Vec<u32>,
    prob: Vec<P>,
}

impl<P: Prob> Rows<P> {
    /// Row `t`: the predecessors of state `t` and the probabilities of
    /// their transitions into it (or the successors, forward).
    #[inline]
    fn of(&self, t: usize) -> (&[u32], &[P]) {
        let (lo, hi) = (self.off[t] as usize, self.off[t + 1] as usize);
        (&self.state[lo..hi], &self.prob[lo..hi])
    }
}

/// An upper bound on `sum_{t >= cap} P(tau > t)` when every state has
/// `E[tau^4] <= k4`: `P(tau > t) <= min_j (k4 / floor(t / j)^4)^j` (Markov's
/// inequality on each of `j` blocks of `floor(t / j)` moves, chained by the
/// Markov property). Infinite when no block length gives a useful bound.
fn tail_bound(k4: f64, cap: usize) -> f64 {
    let bound_at = |t: usize| -> f64 {
        (1..=t.min(256))
            .map(|j| {
                let m = (t / j) as f64;
                (k4 / (m * m * m * m)).min(1.0).powi(j as i32)
            })
            .fold(1.0, f64::min)
    };
    let mut sum = 0.0;
    let mut t = cap.max(1);
    loop {
        let b = bound_at(t);
        if b >= 1.0 {
            return f64::INFINITY;
        }
        sum += b;
        if b < 1e-12 * sum.max(1e-300) || b < 1e-30 {
            return sum;
        }
        t += 1;
        if t > 64 * cap.max(1) {
            return f64::INFINITY;
        }
    }
}
