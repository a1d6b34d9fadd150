"""Shared helpers: greedy evaluation, and the Rust binaries of the round
trips (the ``utree`` command and the ``port_policy`` example), found in
``UTREE_BIN_DIR`` (default: the repository's ``target/release``). Without
them the round-trip tests are skipped, unless ``UTREE_REQUIRE_RUST=1``
(as in CI), which makes a missing binary a failure."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path
from typing import Any, List

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]


def evaluate(policy: Any, env: Any, episodes: int = 50, seed: int = 10_000) -> float:
    """Mean undiscounted return of ``policy.predict`` over ``episodes``
    episodes started from ``env.reset(seed=seed + i)``."""
    returns: List[float] = []
    for i in range(episodes):
        obs, _ = env.reset(seed=seed + i)
        done, total = False, 0.0
        while not done:
            action, _ = policy.predict(obs)
            obs, reward, terminated, truncated, _ = env.step(action)
            total += float(reward)
            done = terminated or truncated
        returns.append(total)
    return float(np.mean(returns))


def _binary(name: str) -> Path:
    d = Path(os.environ.get("UTREE_BIN_DIR", ROOT / "target" / "release"))
    p = d / name
    if not p.exists():
        msg = f"{p} is missing: build it with `cargo build --release -p utree-cli --examples` (or set UTREE_BIN_DIR)"
        if os.environ.get("UTREE_REQUIRE_RUST") == "1":
            pytest.fail(msg)
        pytest.skip(msg)
    return p


@pytest.fixture(scope="session")
def utree_bin() -> Path:
    return _binary("utree")


@pytest.fixture(scope="session")
def port_policy_bin() -> Path:
    return _binary(str(Path("examples") / "port_policy"))


def run(cmd: List[Any]) -> str:
    out = subprocess.run([str(c) for c in cmd], capture_output=True, text=True)
    assert out.returncode == 0, f"{cmd} failed: {out.stderr}"
    return out.stdout


SCHEMA = ROOT / "docs" / "format.schema.json"
VALIDATED: List[str] = []


def validate_file(text: str, name: str) -> None:
    """Check a utree file against docs/format.schema.json (jsonschema)."""
    import json

    import jsonschema

    validator = jsonschema.Draft202012Validator(json.loads(SCHEMA.read_text()))
    errors = sorted(validator.iter_errors(json.loads(text)), key=lambda e: list(e.path))
    assert not errors, f"{name}: " + "; ".join(f"{list(e.path)}: {e.message[:200]}" for e in errors[:3])
    VALIDATED.append(name)


@pytest.fixture(autouse=True, scope="session")
def every_saved_policy_is_checked_against_the_schema():
    """Every file a test saves through ``Policy.save`` is validated."""
    import utree.policy

    original = utree.policy.Policy.save

    def save(self, path):
        original(self, path)
        validate_file(Path(path).read_text(), str(path))

    utree.policy.Policy.save = save
    yield
    utree.policy.Policy.save = original
