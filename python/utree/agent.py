"""Learning agents: ``UTree`` (SANDS, SMGR, KS, IGR, CQI) and ``Sarsa``, the
flat table they are compared against."""

from __future__ import annotations

import json
from os import PathLike
from typing import Any, Callable, Dict, Mapping, Optional, Sequence, Tuple, Union

import gymnasium as gym
import numpy as np

from . import _utree
from ._spaces import Bounds, layout
from .policy import Policy

Callback = Callable[[Dict[str, Any]], Optional[bool]]

_STORES = ("unbiased", "biased")


def _tree_method(method: str, store: str) -> str:
    m, s = str(method).lower(), str(store).lower()
    if s not in _STORES:
        raise ValueError(f"invalid parameter `store` = {store!r}: use 'unbiased' (the paper's unbiased sampling) or 'biased'")
    if m in ("sands", "smgr"):
        if s != "unbiased":
            raise ValueError(f"invalid parameter `store` = {store!r}: {m.upper()} is defined on the unbiased store (store='unbiased')")
        return m
    if m in ("ks", "igr"):
        return ("u" + m) if s == "unbiased" else m
    if m in ("uks", "uigr", "cqi"):
        return m
    if m == "sarsa":
        raise ValueError("invalid parameter `method` = 'sarsa': flat SARSA is utree.Sarsa, not a tree")
    raise ValueError(f"invalid parameter `method` = {method!r}: use 'sands', 'smgr', 'ks', 'igr' or 'cqi'")


def _epsilon(value: Union[float, Tuple[float, float, float], None], hold: Optional[float] = None) -> Dict[str, Any]:
    out: Dict[str, Any] = {} if hold is None else {"epsilon.hold": float(hold)}
    if value is None:
        return out
    if isinstance(value, (int, float)):
        return {**out, "epsilon.start": float(value)}
    start, decay, floor = value
    return {**out, "epsilon.start": float(start), "epsilon.decay": float(decay), "epsilon.min": float(floor)}


class _Agent:
    """What both learners share: learning, acting, the push-style loop."""

    def __init__(
        self,
        method: str,
        observation_space: gym.Space,
        action_space: gym.Space,
        seed: int,
        budget: Optional[int],
        bounds: Optional[Bounds],
        feature_names: Optional[Sequence[str]],
        action_names: Optional[Sequence[str]],
        feature_units: Optional[Sequence[str]],
        sets: Sequence[Tuple[str, Any]],
    ) -> None:
        if not isinstance(seed, (int, np.integer)) or seed < 0:
            raise ValueError(f"invalid parameter `seed` = {seed!r}: use an int >= 0")
        if budget is not None and (not isinstance(budget, (int, np.integer)) or budget < 1):
            raise ValueError(f"invalid parameter `budget` = {budget!r}: use an int >= 1 (episodes)")
        self.observation_space = observation_space
        self.action_space = action_space
        self._layout = layout(observation_space, action_space, bounds, feature_names, action_names, feature_units)
        self._inner = _utree.Learner(
            self._layout.spec_json,
            method,
            int(seed),
            json.dumps([[p, v] for p, v in sets]),
            None if budget is None else int(budget),
            self._layout.shape,
            self._layout.action_start,
        )

    # -- learning -----------------------------------------------------------

    def learn(self, env: gym.Env, episodes: int, callback: Optional[Callback] = None, progress_bar: bool = False) -> "_Agent":
        """Learn ``episodes`` episodes on ``env`` (any ``gymnasium.Env`` with
        these spaces) and return ``self``.

        Every episode starts with ``env.reset(seed=...)``, the seed drawn from
        the run's seed, so that a run replays bit for bit. Terminated steps
        bootstrap from 0, truncated ones (a time limit) from the next
        observation; ``info["is_success"]`` marks a success. ``callback``
        gets a dict of each episode (``episode``, ``length``, ``return``,
        ``terminated``, ``truncated``, ``success``, ``leaves``) and stops the
        learning by returning ``False``.

        The exploration schedule is fitted to a budget: the first ``learn``'s
        episodes, unless ``budget=`` was given. With a budget, ``learn(a)``
        then ``learn(b)`` learns exactly what ``learn(a + b)`` does.

        Errors: if the env raises, or returns a bad observation or reward,
        ``learn`` raises and the agent is left as it was before the call. On
        Ctrl-C it keeps every episode that ended (the one cut is abandoned)
        and raises ``KeyboardInterrupt``.
        """
        if not isinstance(episodes, (int, np.integer)) or episodes < 1:
            raise ValueError(f"invalid parameter `episodes` = {episodes!r}: learn at least one episode")
        self._inner.learn(env, int(episodes), callback, bool(progress_bar))
        return self

    @property
    def episodes(self) -> int:
        """Episodes learned so far."""
        return self._inner.episodes

    # -- acting -------------------------------------------------------------

    def predict(
        self,
        observation: Any,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> Tuple[Union[int, np.ndarray], None]:
        """The greedy action for ``observation`` (as the env gives it: an
        int for ``Discrete``, an array for ``Box``), or an ``int64`` array of
        actions for a batch, and ``None`` (no recurrent state), as
        Stable-Baselines3's ``predict`` returns them."""
        if not deterministic:
            raise ValueError("utree's policies are greedy: predict(..., deterministic=True)")
        return self._inner.predict(observation), None

    def freeze(self) -> Policy:
        """The greedy policy as it is now: a ``Policy`` to save, load or deploy."""
        inner = _utree.FrozenPolicy.from_json(self._inner.freeze_json(), self._layout.shape, self._layout.action_start)
        return Policy(inner, self.observation_space)

    def save(self, path: Union[str, PathLike]) -> None:
        """Save the frozen greedy policy (``freeze().save(path)``)."""
        self.freeze().save(path)

    def checkpoint(self) -> str:
        """The whole learner (samples, statistics) as a utree checkpoint
        (JSON text), which ``utree.load`` and the ``utree`` command read."""
        return self._inner.checkpoint_json()

    # -- inspecting ---------------------------------------------------------

    def stats(self) -> Dict[str, Any]:
        """``leaves`` (visited cells for a table), ``depth``, ``splits`` per
        feature, ``episodes`` learned, current ``epsilon``, ``method``."""
        return self._inner.stats()

    def rules(self, top: Optional[int] = 20) -> str:
        """The ``top`` most visited leaves as readable rules (``None``: all)."""
        return self._inner.rules(top)

    def config(self) -> Dict[str, Any]:
        """The full run configuration (the library's defaults with this
        agent's parameters), once the budget is known. CQI learns with the
        ``utree`` section's ``alpha``, ``gamma``, ``epsilon`` and
        ``max_leaves``, not with the copies in its ``cqi`` section."""
        return json.loads(self._inner.config_json())

    # -- the push-style loop (a robot's own control loop) --------------------

    def begin(self, observation: Any) -> int:
        """Start an episode at ``observation``: the first action. Needs a
        budget (``budget=``, or a ``learn`` before)."""
        return self._inner.begin(observation)

    def step(self, reward: float, observation: Any) -> int:
        """The last action earned ``reward`` and led to ``observation``; the
        episode goes on: learn, and return the next action."""
        return self._inner.step(float(reward), observation)

    def end(self, reward: float, observation: Any, truncated: bool = False, success: bool = False) -> Dict[str, Any]:
        """The last action ended the episode at ``observation``: a terminal
        state (``success=True`` where it reached the goal) or a time limit
        (``truncated=True``). Returns the episode's figures."""
        return self._inner.end(float(reward), observation, bool(truncated), bool(success))

    def abandon(self) -> None:
        """Drop a running push-style episode without closing it."""
        self._inner.abandon()

    def __repr__(self) -> str:
        return f"{type(self).__name__}(method={self._inner.method!r}, episodes={self.episodes})"


class UTree(_Agent):
    """A U-Tree: a decision tree over the observation's features whose
    leaves are the abstract states, grown from one leaf where the data says
    a distinction matters.

    ``method``: ``"sands"`` or ``"smgr"`` (the paper's RL criteria, on the
    unbiased store), ``"ks"`` or ``"igr"`` (on ``store="unbiased"`` or
    ``"biased"``), or ``"cqi"`` (Conservative Q-Improvement). Parameters
    left out take the library's defaults (``docs/rules/utree.md``).
    ``hold``: hold each exploratory action for a heavy-tailed number of
    steps with this exponent (2 is usual; ``None``, the default, explores
    one step at a time; ``docs/exploration.md``). Any
    other setting goes through ``config={"utree.split.min_side": 20}``
    (dotted paths into the run configuration). Out-of-range values raise
    ``ValueError`` naming the parameter.
    """

    def __init__(
        self,
        observation_space: gym.Space,
        action_space: gym.Space,
        method: str = "sands",
        store: str = "unbiased",
        seed: int = 1,
        *,
        budget: Optional[int] = None,
        bounds: Optional[Bounds] = None,
        feature_names: Optional[Sequence[str]] = None,
        action_names: Optional[Sequence[str]] = None,
        feature_units: Optional[Sequence[str]] = None,
        gamma: Optional[float] = None,
        alpha: Optional[float] = None,
        epsilon: Union[float, Tuple[float, float, float], None] = None,
        hold: Optional[float] = None,
        threshold: Optional[float] = None,
        max_leaves: Optional[int] = None,
        config: Optional[Mapping[str, Any]] = None,
    ) -> None:
        m = _tree_method(method, store)
        sets = []
        for key, value in (("utree.gamma", gamma), ("utree.alpha", alpha), ("threshold", threshold), ("utree.max_leaves", max_leaves)):
            if value is not None:
                sets.append((key, value))
        sets += [("utree." + k, v) for k, v in _epsilon(epsilon, hold).items()]
        sets += list((config or {}).items())
        super().__init__(m, observation_space, action_space, seed, budget, bounds, feature_names, action_names, feature_units, sets)


class Sarsa(_Agent):
    """Flat SARSA: one Q-value per (cell, action), continuous features cut
    into ``bins`` equal bins over their bounds. The baseline U-Tree is
    measured against. ``hold`` as for ``UTree``."""

    def __init__(
        self,
        observation_space: gym.Space,
        action_space: gym.Space,
        seed: int = 1,
        *,
        budget: Optional[int] = None,
        bounds: Optional[Bounds] = None,
        feature_names: Optional[Sequence[str]] = None,
        action_names: Optional[Sequence[str]] = None,
        feature_units: Optional[Sequence[str]] = None,
        gamma: Optional[float] = None,
        alpha: Optional[float] = None,
        epsilon: Union[float, Tuple[float, float, float], None] = None,
        hold: Optional[float] = None,
        bins: Optional[int] = None,
        config: Optional[Mapping[str, Any]] = None,
    ) -> None:
        sets = []
        for key, value in (("sarsa.gamma", gamma), ("sarsa.alpha", alpha), ("sarsa.bins", bins)):
            if value is not None:
                sets.append((key, value))
        sets += [("sarsa." + k, v) for k, v in _epsilon(epsilon, hold).items()]
        sets += list((config or {}).items())
        super().__init__("sarsa", observation_space, action_space, seed, budget, bounds, feature_names, action_names, feature_units, sets)
