"""Gymnasium spaces as utree's features and actions.

A ``Box`` of shape ``(n,)`` gives ``n`` features: continuous with the box's
bounds for a float dtype, discrete for an integer dtype. ``Discrete(n,
start)`` gives one discrete feature ``start..start+n-1``, ``MultiDiscrete``
and ``MultiBinary`` one discrete feature per entry. Actions must be
``Discrete``.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from typing import Any, Optional, Sequence, Tuple

import numpy as np
from gymnasium import spaces

Bounds = Sequence[Optional[Tuple[float, float]]]


class UnsupportedSpaceError(ValueError):
    """A space utree cannot learn on (continuous actions, images, ``Dict``...)."""


@dataclass(frozen=True)
class Layout:
    """How a pair of spaces maps onto utree's spec."""

    spec: dict
    """The spec (``EnvSpec`` as a dict: name, features, actions)."""
    shape: str
    """``"scalar"`` for a ``Discrete`` observation, ``"vector"`` otherwise."""
    action_start: int
    """The first action of the ``Discrete`` action space."""
    names_given: bool
    """Whether the feature names are the caller's own (``feature_names=``)."""

    @property
    def spec_json(self) -> str:
        return json.dumps(self.spec)

    @property
    def n_features(self) -> int:
        return len(self.spec["features"])


def _bound(v: Any, dtype: np.dtype) -> float:
    # float32 bounds at their shortest decimal (4.8, not 4.800000190734863),
    # so that they equal the same bounds written in f64.
    if dtype == np.float32:
        return float(str(np.float32(v)))
    return float(v)


def _discrete(name: str, lo: int, hi: int) -> dict:
    return {"name": name, "kind": {"Discrete": {"min": int(lo), "max": int(hi)}}, "unit": ""}


def _continuous(name: str, lo: float, hi: float) -> dict:
    return {"name": name, "kind": {"Continuous": {"low": lo, "high": hi}}, "unit": ""}


def _names(n: int, scalar: bool, feature_names: Optional[Sequence[str]]) -> list:
    if feature_names is None:
        return ["obs"] if scalar else [f"obs[{i}]" for i in range(n)]
    names = [str(s) for s in feature_names]
    if len(names) != n:
        raise ValueError(f"feature_names has {len(names)} names but the observation space has {n} features")
    if len(set(names)) != len(names):
        raise ValueError(f"feature_names must be unique; got {names}")
    return names


def _check_bounds(bounds: Optional[Bounds], n: int) -> list:
    if bounds is None:
        return [None] * n
    out = list(bounds)
    if len(out) != n:
        raise ValueError(f"bounds has {len(out)} entries but the observation space has {n} dimensions; give one (low, high) pair (or None) per dimension")
    for i, b in enumerate(out):
        if b is None:
            continue
        lo, hi = float(b[0]), float(b[1])
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise ValueError(f"bounds[{i}] = {tuple(b)}: use finite bounds with low < high")
    return out


def observation_features(space: spaces.Space, bounds: Optional[Bounds] = None, feature_names: Optional[Sequence[str]] = None) -> Tuple[list, str]:
    """The features of an observation space, and the shape of one observation."""
    if isinstance(space, spaces.Discrete):
        names = _names(1, True, feature_names)
        if bounds is not None:
            raise ValueError("bounds= applies to a Box's dimensions; a Discrete observation has its own range")
        start = int(space.start)
        return [_discrete(names[0], start, start + int(space.n) - 1)], "scalar"
    if isinstance(space, spaces.MultiDiscrete):
        if len(space.shape) != 1:
            raise UnsupportedSpaceError(f"a MultiDiscrete observation of shape {space.shape} is not supported; flatten it to one dimension (gymnasium.wrappers.FlattenObservation)")
        n = int(space.shape[0])
        names = _names(n, False, feature_names)
        start = np.zeros(n, dtype=np.int64) if getattr(space, "start", None) is None else np.asarray(space.start)
        return [_discrete(names[i], int(start[i]), int(start[i]) + int(space.nvec[i]) - 1) for i in range(n)], "vector"
    if isinstance(space, spaces.MultiBinary):
        if len(space.shape) != 1:
            raise UnsupportedSpaceError(f"a MultiBinary observation of shape {space.shape} is not supported; flatten it to one dimension (gymnasium.wrappers.FlattenObservation)")
        n = int(space.shape[0])
        names = _names(n, False, feature_names)
        return [_discrete(names[i], 0, 1) for i in range(n)], "vector"
    if isinstance(space, spaces.Box):
        if len(space.shape) != 1:
            raise UnsupportedSpaceError(
                f"a Box observation of shape {space.shape} is not supported: U-Tree splits on a vector of features. "
                "Image observations need features extracted first; a small multi-dimensional Box of features can be "
                "flattened with gymnasium.wrappers.FlattenObservation"
            )
        n = int(space.shape[0])
        names = _names(n, False, feature_names)
        over = _check_bounds(bounds, n)
        feats = []
        integer = np.issubdtype(space.dtype, np.integer)
        for i in range(n):
            if over[i] is not None:
                lo, hi = float(over[i][0]), float(over[i][1])
            else:
                lo, hi = _bound(space.low[i], space.dtype), _bound(space.high[i], space.dtype)
                if not (math.isfinite(lo) and math.isfinite(hi)):
                    raise ValueError(
                        f"observation dimension {i} (`{names[i]}`) is unbounded ([{lo}, {hi}]) in the Box; "
                        f"pass bounds=[(low, high), ...] with nominal bounds for every dimension (None keeps the Box's). "
                        "Values outside them stay valid: the bounds only place a flat table's bins and a tree's starting grid"
                    )
            if integer:
                feats.append(_discrete(names[i], math.ceil(lo), math.floor(hi)))
            else:
                feats.append(_continuous(names[i], lo, hi))
        return feats, "vector"
    if isinstance(space, (spaces.Dict, spaces.Tuple)):
        raise UnsupportedSpaceError(
            f"a {type(space).__name__} observation space is not supported: U-Tree learns on one vector of features. "
            "Flatten it with gymnasium.wrappers.FlattenObservation (a Box), or pick the entries you need"
        )
    raise UnsupportedSpaceError(f"a {type(space).__name__} observation space is not supported; use Box, Discrete, MultiDiscrete or MultiBinary")


def action_count(space: spaces.Space) -> Tuple[int, int]:
    """``(n, start)`` of a ``Discrete`` action space."""
    if isinstance(space, spaces.Discrete):
        return int(space.n), int(space.start)
    if isinstance(space, spaces.Box):
        raise UnsupportedSpaceError(
            f"a continuous action space ({space}) is not supported: U-Tree chooses among discrete actions. "
            "Offer a few fixed actions instead (for example a wrapper whose Discrete(k) actions map to torques)"
        )
    raise UnsupportedSpaceError(
        f"a {type(space).__name__} action space is not supported: U-Tree needs a Discrete action space "
        "(a MultiDiscrete one can be flattened into Discrete(prod(nvec)) by a wrapper)"
    )


def layout(
    observation_space: spaces.Space,
    action_space: spaces.Space,
    bounds: Optional[Bounds] = None,
    feature_names: Optional[Sequence[str]] = None,
    action_names: Optional[Sequence[str]] = None,
    feature_units: Optional[Sequence[str]] = None,
    name: str = "gymnasium",
) -> Layout:
    """The spec of a pair of spaces."""
    if not isinstance(observation_space, spaces.Space) or not isinstance(action_space, spaces.Space):
        raise TypeError("pass gymnasium spaces: UTree(env.observation_space, env.action_space)")
    features, shape = observation_features(observation_space, bounds, feature_names)
    if feature_units is not None:
        units = [str(u) for u in feature_units]
        if len(units) != len(features):
            raise ValueError(f"feature_units has {len(units)} units but the observation space has {len(features)} features")
        for f, u in zip(features, units):
            f["unit"] = u
    n, start = action_count(action_space)
    if action_names is None:
        actions = [str(start + i) for i in range(n)]
    else:
        actions = [str(a) for a in action_names]
        if len(actions) != n:
            raise ValueError(f"action_names has {len(actions)} names but the action space has {n} actions")
    spec = {"name": name, "features": features, "actions": actions}
    return Layout(spec=spec, shape=shape, action_start=start, names_given=feature_names is not None)
