//! [`FrozenTree`]: a U-Tree's policy without its learner: the splits, each
//! leaf's Q-values, greedy action and visit count, and no samples; the
//! number of leaves it was learned with and the mode it recommends.

use super::file::{self, FileKind, Header};
use super::{compact, ActMode, Policy};
use crate::env::EnvSpec;
use crate::error::{Error, Result};
use crate::q::argmax;
use crate::rng::Rng;
use crate::tree::{descend_links, links_of, walk_nodes, LeafId, Link, Node, SampleStore, Tree, TreeView};
use serde::{Deserialize, Serialize};

/// A frozen tree policy: acts greedily on the Q-values its tree had when
/// it was frozen ([`UTree::freeze`](crate::learn::UTree::freeze), which
/// compacts it), or in its recommended [`ActMode`].
#[derive(Debug, Clone, PartialEq)]
pub struct FrozenTree {
    spec: EnvSpec,
    method: String,
    params: serde_json::Value,
    nodes: Vec<Node>,
    /// Q-values, leaves x actions, row-major.
    q: Vec<f64>,
    greedy: Vec<u16>,
    visits: Vec<u64>,
    links: Vec<Link>,
    /// Leaves of the learning tree it was frozen from (before compaction).
    learned_leaves: usize,
    /// The recommended way to act.
    mode: ActMode,
}

/// What a frozen tree saves besides its header (spec, method, parameters).
#[derive(Serialize)]
struct BodyOut<'a> {
    nodes: &'a [Node],
    q: &'a [f64],
    greedy: &'a [u16],
    visits: &'a [u64],
    learned_leaves: usize,
    mode: ActMode,
}

/// The same, as it is read.
#[derive(Deserialize)]
struct Body {
    nodes: Vec<Node>,
    q: Vec<f64>,
    greedy: Vec<u16>,
    visits: Vec<u64>,
    /// Absent from files written before compaction: the tree's own leaves
    /// (such a file holds the learning tree as it was).
    #[serde(default)]
    learned_leaves: Option<usize>,
    /// Absent from files written before the modes: greedy.
    #[serde(default)]
    mode: ActMode,
}

impl FrozenTree {
    /// Freeze a learning tree as it is, every leaf kept (see
    /// [`compacted`](Self::compacted)), to act greedily. `method` and
    /// `params` describe the learner (they go into the saved header).
    pub fn from_tree<S: SampleStore>(tree: &Tree<S>, method: &str, params: serde_json::Value) -> Self {
        let n = tree.n_leaves() as LeafId;
        let q: Vec<f64> = (0..n).flat_map(|l| tree.q(l).iter().copied()).collect();
        let greedy = (0..n).map(|l| argmax(tree.q(l)) as u16).collect();
        let visits = tree.leaves().iter().map(|l| l.visits).collect();
        let nodes = tree.nodes().to_vec();
        let links = links_of(&nodes, tree.spec().n_features()).expect("a learning tree's links are valid");
        FrozenTree {
            spec: tree.spec().clone(),
            method: method.to_string(),
            params,
            nodes,
            q,
            greedy,
            visits,
            links,
            learned_leaves: n as usize,
            mode: ActMode::Greedy,
        }
    }

    /// A frozen tree from its parts, for a tree written by hand: `nodes`
    /// as a learning tree holds them (the root is node 0,
    /// `obs[feature] <= threshold` goes left, a split's children are
    /// adjacent nodes `right = left + 1`, the leaves are numbered `0..n`)
    /// and `q`, each leaf's Q-values (leaves x actions, row-major). Each
    /// leaf's greedy action is the argmax of its row (ties to the lowest
    /// action index). It acts greedily, counts no visits, was "learned"
    /// with its own leaves, and saves `method` with no parameters (`null`).
    ///
    /// Checked as a loaded file is, and more: the spec, every node reached
    /// exactly once from the root, child indices and features in range,
    /// finite thresholds, split scores (exports print them; 0 suits a
    /// hand-written split) and Q-values, and one row of Q-values per leaf.
    /// A bad part is an [`Error::InvalidParam`] naming it.
    pub fn from_nodes(spec: &EnvSpec, method: &str, nodes: Vec<Node>, q: Vec<f64>) -> Result<Self> {
        spec.validate()?;
        let a = spec.n_actions();
        let n_leaves = nodes.iter().filter(|n| matches!(n, Node::Leaf { .. })).count();
        if Some(q.len()) != n_leaves.checked_mul(a) {
            return Err(Error::param(
                "q",
                format!("{} values", q.len()),
                format!(
                    "{n_leaves} leaves of {a} actions need {} Q-values (leaves x actions, row-major)",
                    n_leaves * a
                ),
            ));
        }
        for (i, n) in nodes.iter().enumerate() {
            if let Node::Split { score, .. } = n {
                if !score.is_finite() {
                    return Err(Error::param(
                        "nodes",
                        format!("node {i} with the score {score}"),
                        "a split's score must be finite (0 for a hand-written split)",
                    ));
                }
            }
        }
        let summary = format!("{} nodes", nodes.len());
        let body = Body {
            greedy: q.chunks(a).map(|row| argmax(row) as u16).collect(),
            visits: vec![0; n_leaves],
            learned_leaves: Some(n_leaves),
            mode: ActMode::Greedy,
            nodes,
            q,
        };
        FrozenTree::build(spec.clone(), method.to_string(), serde_json::Value::Null, body).map_err(|e| match e {
            Error::Load(m) => {
                let reason = ["corrupt frozen tree: ", "corrupt tree: "]
                    .iter()
                    .find_map(|p| m.strip_prefix(p))
                    .unwrap_or(&m);
                Error::param("nodes", summary, reason)
            }
            e => e,
        })
    }

    /// The same policy with every split whose two children are leaves of
    /// one greedy action merged into one leaf, bottom-up until nothing
    /// merges: it acts as this tree on every observation, with fewer or
    /// as many leaves. A merged leaf sums its leaves' visits and holds the
    /// visit-weighted mean of their Q-values (the rule and its one
    /// exception: the `compact` module). Compacting again changes nothing;
    /// the mode and [`learned_leaves`](Self::learned_leaves) stay.
    pub fn compacted(&self) -> FrozenTree {
        let parts = compact::Parts {
            nodes: self.nodes.clone(),
            q: self.q.clone(),
            greedy: self.greedy.clone(),
            visits: self.visits.clone(),
        };
        let c = compact::compact(&parts, self.spec.n_actions());
        let links = links_of(&c.nodes, self.spec.n_features()).expect("compaction keeps children side by side");
        FrozenTree {
            spec: self.spec.clone(),
            method: self.method.clone(),
            params: self.params.clone(),
            nodes: c.nodes,
            q: c.q,
            greedy: c.greedy,
            visits: c.visits,
            links,
            learned_leaves: self.learned_leaves,
            mode: self.mode,
        }
    }

    /// Check every part of a frozen tree before building it: the structure
    /// (every node reached exactly once from the root, leaf ids `0..n`),
    /// the array lengths, finite thresholds and Q-values, greedy actions
    /// that are the Q-values' argmax, a count of learned leaves no smaller
    /// than the tree's, and the mode.
    fn build(spec: EnvSpec, method: String, params: serde_json::Value, b: Body) -> Result<Self> {
        spec.validate()?;
        let Body {
            nodes,
            q,
            greedy,
            visits,
            learned_leaves,
            mode,
        } = b;
        let bad = |m: String| Error::Load(format!("corrupt frozen tree: {m}"));
        let mut leaf_seen = vec![false; nodes.len()];
        let mut n_leaves = 0usize;
        walk_nodes(&nodes, spec.n_features(), |_, leaf, _| {
            let s = leaf_seen
                .get_mut(leaf as usize)
                .ok_or_else(|| format!("leaf id {leaf} past the {} nodes", nodes.len()))?;
            if std::mem::replace(s, true) {
                return Err(format!("leaf {leaf} appears twice"));
            }
            n_leaves += 1;
            Ok(())
        })
        .map_err(bad)?;
        if leaf_seen[..n_leaves].iter().any(|s| !s) {
            return Err(bad(format!("leaf ids are not 0..{n_leaves}")));
        }
        let a = spec.n_actions();
        if q.len() != n_leaves * a || greedy.len() != n_leaves || visits.len() != n_leaves {
            return Err(bad(format!(
                "{n_leaves} leaves of {a} actions need {} Q-values, {n_leaves} greedy actions and visit counts; \
                 the file has {}, {} and {}",
                n_leaves * a,
                q.len(),
                greedy.len(),
                visits.len()
            )));
        }
        if let Some(i) = q.iter().position(|v| !v.is_finite()) {
            return Err(bad(format!("Q-value {i} is {}", q[i])));
        }
        for (l, &g) in greedy.iter().enumerate() {
            if g as usize != argmax(&q[l * a..(l + 1) * a]) {
                return Err(bad(format!("leaf {l}'s greedy action {g} is not its best Q-value")));
            }
        }
        let learned_leaves = learned_leaves.unwrap_or(n_leaves);
        if learned_leaves < n_leaves {
            return Err(bad(format!(
                "it was learned with {learned_leaves} leaves but holds {n_leaves}; compaction only merges leaves"
            )));
        }
        mode.validate().map_err(|e| bad(format!("its recommended mode: {e}")))?;
        let links = links_of(&nodes, spec.n_features())?;
        Ok(FrozenTree {
            spec,
            method,
            params,
            nodes,
            q,
            greedy,
            visits,
            links,
            learned_leaves,
            mode,
        })
    }

    /// The features and actions the tree acts on.
    pub fn spec(&self) -> &EnvSpec {
        &self.spec
    }
    /// Number of leaves.
    pub fn n_leaves(&self) -> usize {
        self.greedy.len()
    }
    /// Leaves of the learning tree it was frozen from: [`n_leaves`](Self::n_leaves)
    /// before compaction.
    pub fn learned_leaves(&self) -> usize {
        self.learned_leaves
    }
    /// The recommended way to act ([`ActMode::Greedy`] unless set with
    /// [`with_mode`](Self::with_mode)).
    pub fn mode(&self) -> ActMode {
        self.mode
    }
    /// The same tree recommending `mode` (checked; saved with the tree).
    pub fn with_mode(mut self, mode: ActMode) -> Result<Self> {
        mode.validate()?;
        self.mode = mode;
        Ok(self)
    }
    /// The action for `obs` in the recommended [`mode`](Self::mode), the
    /// draws taken from `rng` ([`Policy::act_with`]).
    pub fn act_in_mode(&self, obs: &[f64], rng: &mut Rng) -> Result<usize> {
        self.act_with(obs, self.mode, rng)
    }
    /// The method that learned the tree (a criterion's name).
    pub fn method(&self) -> &str {
        &self.method
    }
    /// The learner's parameters, as saved.
    pub fn params(&self) -> &serde_json::Value {
        &self.params
    }

    /// The leaf of an observation, after checking it against the spec.
    pub fn leaf(&self, obs: &[f64]) -> Result<LeafId> {
        self.spec.check_observation(obs)?;
        Ok(self.leaf_unchecked(obs))
    }

    #[inline]
    fn leaf_unchecked(&self, obs: &[f64]) -> LeafId {
        let node = descend_links(&self.links, 0, |f| obs[f]);
        self.links[node as usize].left
    }

    /// The greedy action of a leaf.
    pub fn greedy(&self, leaf: LeafId) -> usize {
        self.greedy[leaf as usize] as usize
    }

    /// The header this tree saves with.
    pub fn header(&self) -> Header {
        Header::new(FileKind::FrozenTree, &self.method, self.params.clone(), &self.spec)
    }

    /// Save as a self-describing JSON file ([`super::Header`] + body).
    pub fn to_json(&self) -> Result<String> {
        let body = BodyOut {
            nodes: &self.nodes,
            q: &self.q,
            greedy: &self.greedy,
            visits: &self.visits,
            learned_leaves: self.learned_leaves,
            mode: self.mode,
        };
        file::write(&self.header(), &body)
    }

    /// Load a file written by [`to_json`](Self::to_json), checking all of it.
    pub fn from_json(s: &str) -> Result<Self> {
        let (h, body) = file::split(s)?;
        Self::from_parts(h, body)
    }

    /// Build from a file's checked header and its body's text.
    pub(crate) fn from_parts(h: Header, body: &str) -> Result<Self> {
        let b: Body = file::read_body(&h, body, FileKind::FrozenTree)?;
        FrozenTree::build(h.spec, h.method, h.params, b)
    }

    /// Load a file and check that it was made for `spec` (features, kinds,
    /// bounds, units and actions); the error names the first difference.
    pub fn load_for(s: &str, spec: &EnvSpec) -> Result<Self> {
        let t = FrozenTree::from_json(s)?;
        file::check_fits(&t.spec, spec)?;
        Ok(t)
    }
}

impl Policy for FrozenTree {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }
    fn act(&self, obs: &[f64]) -> Result<usize> {
        Ok(self.greedy(self.leaf(obs)?))
    }
    fn action_values(&self, obs: &[f64]) -> Result<Option<&[f64]>> {
        let l = self.leaf(obs)? as usize;
        let a = self.spec.n_actions();
        Ok(Some(&self.q[l * a..(l + 1) * a]))
    }
    fn visits_at(&self, obs: &[f64]) -> Result<Option<u64>> {
        Ok(Some(self.visits[self.leaf(obs)? as usize]))
    }
}

impl TreeView for FrozenTree {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }
    fn nodes(&self) -> &[Node] {
        &self.nodes
    }
    fn q(&self, leaf: LeafId) -> &[f64] {
        let a = self.spec.n_actions();
        &self.q[leaf as usize * a..(leaf as usize + 1) * a]
    }
    fn n_leaves(&self) -> usize {
        self.greedy.len()
    }
    fn visits(&self, leaf: LeafId) -> u64 {
        self.visits[leaf as usize]
    }
}
