"""Conversions between Gymnasium's observations and those of utree's Rust
ports of the classic tasks (``docs/rules/classic.md``), for
``utree.load(path, env, observation=...)`` and ``bounds=``.

- FrozenLake and CliffWalking: Gymnasium observes one state index
  ``row * ncol + col``; the ports observe ``(row, col)``, two features a
  tree can split on.
- CartPole: Gymnasium's Box has unbounded velocities and twice the
  termination limits as bounds; the port declares the limits and nominal
  velocity bounds (values outside them stay valid).
"""

from __future__ import annotations

import math
from typing import Any, Callable, List, Tuple

import numpy as np


def grid_cell(ncol: int) -> Callable[[Any], np.ndarray]:
    """A state index ``row * ncol + col`` as ``[row, col]``."""
    if ncol < 1:
        raise ValueError(f"ncol = {ncol}: a grid has at least one column")

    def convert(index: Any) -> np.ndarray:
        i = int(index)
        return np.array([i // ncol, i % ncol], dtype=np.float64)

    return convert


frozen_lake_8x8 = grid_cell(8)
"""FrozenLake8x8-v1's state index as the port's ``(row, col)``."""

frozen_lake_4x4 = grid_cell(4)
"""FrozenLake-v1's (4 x 4) state index as ``(row, col)``."""

cliff_walking = grid_cell(12)
"""CliffWalking-v1's state index as the port's ``(row, col)``."""


def cell_index(ncol: int) -> Callable[[Any], int]:
    """The inverse of ``grid_cell``: ``[row, col]`` as ``row * ncol + col``."""

    def convert(cell: Any) -> int:
        row, col = (int(v) for v in cell)
        return row * ncol + col

    return convert


_THETA = 12 * 2 * math.pi / 360

CARTPOLE_BOUNDS: List[Tuple[float, float]] = [(-2.4, 2.4), (-3.0, 3.0), (-_THETA, _THETA), (-3.5, 3.5)]
"""The port's CartPole bounds (``x``, ``x_dot``, ``theta``, ``theta_dot``):
``bounds=CARTPOLE_BOUNDS`` makes CartPole-v1's spaces fit a port's file."""

CARTPOLE_NAMES: List[str] = ["x", "x_dot", "theta", "theta_dot"]
"""The port's CartPole feature names."""

CARTPOLE_PORT = dict(
    bounds=CARTPOLE_BOUNDS,
    feature_names=CARTPOLE_NAMES,
    feature_units=["m", "m/s", "rad", "rad/s"],
    action_names=["push_left", "push_right"],
)
"""The port's whole CartPole spec: ``utree.UTree(env.observation_space,
env.action_space, **CARTPOLE_PORT)`` learns on Gymnasium's CartPole-v1 a
policy whose file ``FrozenTree::load_for`` accepts for the Rust port."""
