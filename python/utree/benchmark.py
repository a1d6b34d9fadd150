"""``compare``: every method on every seed against flat SARSA, each final
policy played frozen, with means, 95% confidence intervals and differences
paired by seed: the Rust ``utree_lab::compare`` on Python envs."""

from __future__ import annotations

import json
from typing import Any, Callable, Dict, Iterable, List, Mapping, Optional, Sequence, Tuple

import gymnasium as gym

from . import _utree
from ._spaces import Bounds, layout


class Comparison:
    """The figures of a comparison.

    ``summary`` is the Rust summary: per method, each figure's ``mean`` and
    ``ci95`` over the seeds (``greedy_return``, ``greedy_success_rate``,
    ``success_rate`` while learning, ``leaves``, ``wall_s``, ...), and the
    paired differences to SARSA of the success rate while learning.
    ``runs`` holds every run's record. Returns are undiscounted.
    """

    def __init__(self, inner: "_utree.ComparisonResult") -> None:
        self._inner = inner
        self.summary: Dict[str, Any] = json.loads(inner.summary_json())
        self.runs: List[Dict[str, Any]] = json.loads(inner.runs_json())

    def mean_ci(self, method: str, key: str) -> Tuple[float, float]:
        """Mean and 95% CI half-width of ``key`` over ``method``'s seeds."""
        return self._inner.mean_ci(method, key)

    def paired(self, method: str, key: str) -> Dict[str, float]:
        """``method`` minus flat SARSA on ``key``, paired by seed:
        ``mean``, ``ci95``, ``ahead`` (seeds where ``method`` is better),
        ``n`` (seeds)."""
        mean, ci, ahead, n = self._inner.paired(method, key)
        return {"mean": mean, "ci95": ci, "ahead": ahead, "n": n}

    def table(self) -> str:
        """The markdown table of the Rust ``compare``."""
        return self._inner.table()

    def __str__(self) -> str:
        return self.table()


def compare(
    make_env: Callable[[int], gym.Env],
    methods: Sequence[str] = ("sarsa", "sands", "smgr"),
    seeds: Iterable[int] = range(1, 6),
    episodes: int = 2000,
    *,
    eval_episodes: int = 100,
    eval_max_steps: int = 10_000,
    bounds: Optional[Bounds] = None,
    feature_names: Optional[Sequence[str]] = None,
    config: Optional[Mapping[str, Any]] = None,
    progress_bar: bool = False,
) -> Comparison:
    """Learn every method in ``methods`` on every seed for ``episodes``
    episodes on ``make_env(seed)``, then play each final policy frozen
    (greedy) for ``eval_episodes`` episodes, and report the figures
    (``Comparison``). Methods: ``sarsa``, ``sands``, ``smgr``, ``ks``,
    ``uks``, ``igr``, ``uigr``, ``cqi``; every learner takes the library's
    defaults, with ``config`` (dotted paths, as ``UTree``'s) on top.

    The runs share the CPU's cores with the GIL released around the
    learning; an env's own Python code runs one call at a time.
    """
    seeds = [int(s) for s in seeds]
    if not seeds:
        raise ValueError("invalid parameter `seeds`: give at least one seed")
    probe = make_env(seeds[0])
    try:
        lay = layout(probe.observation_space, probe.action_space, bounds, feature_names)
    finally:
        close = getattr(probe, "close", None)
        if callable(close):
            close()
    sets = json.dumps([[k, v] for k, v in (config or {}).items()])
    inner = _utree.compare(
        make_env,
        lay.spec_json,
        lay.shape,
        lay.action_start,
        [str(m) for m in methods],
        seeds,
        int(episodes),
        sets,
        int(eval_episodes),
        int(eval_max_steps),
        bool(progress_bar),
    )
    return Comparison(inner)
