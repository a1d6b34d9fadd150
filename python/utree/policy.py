"""Frozen policies: saved, loaded (in Python, in Rust, by the ``utree``
command) and asked for actions."""

from __future__ import annotations

import json
from os import PathLike
from pathlib import Path
from typing import Any, Callable, Optional, Sequence, Tuple, Union

import gymnasium as gym
import numpy as np

from . import _utree
from ._spaces import Bounds, action_count, layout

Observation = Callable[[Any], Any]


def _is_batch(observation: Any, space: Optional[gym.Space]) -> bool:
    single = 0 if isinstance(space, gym.spaces.Discrete) else 1
    return np.ndim(observation) > single


class Policy:
    """A frozen greedy policy (a tree, or a flat table): no learning.

    ``predict`` takes observations as the env gives them; with an
    ``observation`` conversion (``utree.load(path, env, observation=fn)``)
    each observation goes through ``fn`` first, which returns the file's
    features.
    """

    def __init__(self, inner: "_utree.FrozenPolicy", observation_space: Optional[gym.Space] = None, observation: Optional[Observation] = None) -> None:
        self._inner = inner
        self.observation_space = observation_space
        self._observation = observation

    def _convert(self, observation: Any) -> Any:
        if self._observation is None:
            return observation
        if _is_batch(observation, self.observation_space):
            return np.stack([np.asarray(self._observation(o), dtype=np.float64) for o in observation])
        return np.asarray(self._observation(observation), dtype=np.float64)

    def predict(self, observation: Any, state: Any = None, episode_start: Any = None, deterministic: bool = True) -> Tuple[Union[int, np.ndarray], None]:
        """The greedy action (an int), or an ``int64`` array for a batch,
        and ``None``, as Stable-Baselines3's ``predict`` returns them."""
        if not deterministic:
            raise ValueError("utree's policies are greedy: predict(..., deterministic=True)")
        return self._inner.predict(self._convert(observation)), None

    def action_values(self, observation: Any) -> np.ndarray:
        """The Q-values behind ``predict``: ``(n_actions,)``, or ``(k, n_actions)`` for a batch."""
        return self._inner.action_values(self._convert(observation))

    def rules(self, top: Optional[int] = 20) -> str:
        """The ``top`` most visited leaves of a tree policy as readable rules."""
        return self._inner.rules(top)

    def to_json(self) -> str:
        """The policy file's text."""
        return self._inner.to_json()

    def save(self, path: Union[str, PathLike]) -> None:
        """Write the policy file (``FrozenTree::load_for`` in Rust, ``utree
        act`` / ``utree export`` on the command line, ``utree.load`` here)."""
        Path(path).write_text(self._inner.to_json())

    @property
    def kind(self) -> str:
        """``"tree"`` or ``"table"``."""
        return self._inner.kind

    @property
    def size(self) -> int:
        """Leaves of a tree, cells of a table."""
        return self._inner.size

    @property
    def spec(self) -> dict:
        """The file's features and actions."""
        return json.loads(self._inner.spec_json)

    def __repr__(self) -> str:
        return f"Policy(kind={self.kind!r}, size={self.size})"


def loads(
    text: str,
    env: Optional[gym.Env] = None,
    *,
    bounds: Optional[Bounds] = None,
    feature_names: Optional[Sequence[str]] = None,
    observation: Optional[Observation] = None,
) -> Policy:
    """``load`` of a file's text."""
    if env is None:
        if observation is not None or bounds is not None or feature_names is not None:
            raise ValueError("bounds=, feature_names= and observation= describe an env's observations: pass the env too")
        return Policy(_utree.FrozenPolicy.from_json(text, "vector"))
    obs_space, act_space = env.observation_space, env.action_space
    n_actions, start = action_count(act_space)
    if observation is not None:
        # The env's observations are converted: the file's spec is checked
        # on each converted observation, and the actions here.
        if bounds is not None or feature_names is not None:
            raise ValueError("with observation=, the conversion gives the file's features: leave out bounds= and feature_names=")
        inner = _utree.FrozenPolicy.from_json(text, "vector", start, None, False, n_actions)
        return Policy(inner, obs_space, observation)
    lay = layout(obs_space, act_space, bounds, feature_names)
    inner = _utree.FrozenPolicy.from_json(text, lay.shape, start, lay.spec_json, lay.names_given)
    return Policy(inner, obs_space)


def load(
    path: Union[str, PathLike],
    env: Optional[gym.Env] = None,
    *,
    bounds: Optional[Bounds] = None,
    feature_names: Optional[Sequence[str]] = None,
    observation: Optional[Observation] = None,
) -> Policy:
    """Load a utree policy file (a frozen tree or table, or a checkpoint,
    written in Python, in Rust or by the ``utree`` command).

    With ``env``, the file must fit its spaces: the number of features and
    of actions, each feature's kind and bounds (the Box's, or ``bounds=``),
    and the names where ``feature_names=`` gives them; a misfit raises
    ``utree.SpecMismatchError`` (a ``ValueError``) naming the difference.
    Where the file was learned on observations that differ from the env's
    by design (a Rust port's (row, col) against a state index), pass
    ``observation=fn``, a conversion from the env's observation to the
    file's features (``utree.conversions``).
    """
    return loads(Path(path).read_text(), env, bounds=bounds, feature_names=feature_names, observation=observation)
