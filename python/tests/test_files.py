"""Files that travel both ways: a policy learned in Python is read by the
``utree`` command, one learned in Rust is loaded here, and both choose the
same action on every observation tried. The env's spaces are checked
against the file's spec."""

from __future__ import annotations

import subprocess
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import utree
from conftest import evaluate, run

BOUNDS = utree.conversions.CARTPOLE_BOUNDS
N = 10_000


def cartpole_observations(rng: np.random.Generator) -> np.ndarray:
    # Inside and outside the nominal bounds (values outside stay valid).
    scale = np.array([3.0, 4.0, 0.3, 4.5])
    return rng.uniform(-1, 1, size=(N, 4)) * scale


def utree_act(utree_bin: Path, policy: Path, obs: np.ndarray, tmp_path: Path) -> np.ndarray:
    f = tmp_path / "obs.txt"
    np.savetxt(f, obs, fmt="%r" if obs.dtype == object else "%.17g")
    return np.array([int(v) for v in run([utree_bin, "act", policy, f]).split()])


@pytest.mark.parametrize("make", ["sands", "sarsa"])
def test_python_to_rust(make, utree_bin, tmp_path):
    env = gym.make("CartPole-v1")
    if make == "sarsa":
        agent = utree.Sarsa(env.observation_space, env.action_space, bounds=BOUNDS)
    else:
        agent = utree.UTree(env.observation_space, env.action_space, bounds=BOUNDS)
    agent.learn(env, 200)
    path = tmp_path / "policy.json"
    agent.save(path)
    obs = cartpole_observations(np.random.default_rng(7))
    ours, _ = agent.predict(obs)
    theirs = utree_act(utree_bin, path, obs, tmp_path)
    assert theirs.shape == (N,) and (ours == theirs).all()
    assert len(set(ours.tolist())) == 2, "a policy that always does the same proves little"
    # And back: the file loads here with the env's spaces and acts alike.
    loaded = utree.load(path, env, bounds=BOUNDS)
    assert (loaded.predict(obs)[0] == ours).all()


@pytest.mark.parametrize("method", ["sands", "sarsa"])
def test_rust_to_python_cartpole(method, port_policy_bin, utree_bin, tmp_path):
    path = tmp_path / "port.json"
    run([port_policy_bin, "--env", "cartpole", "--method", method, "--episodes", "300", "--out", path])
    env = gym.make("CartPole-v1")
    # The port's bounds differ from Gymnasium's Box by design.
    with pytest.raises(utree.SpecMismatchError, match="feature 0"):
        utree.load(path, env, bounds=[(-4.8, 4.8), (-3, 3), (-0.42, 0.42), (-3.5, 3.5)])
    policy = utree.load(path, env, bounds=BOUNDS, feature_names=utree.conversions.CARTPOLE_NAMES)
    obs = cartpole_observations(np.random.default_rng(8))
    ours, _ = policy.predict(obs)
    theirs = utree_act(utree_bin, path, obs, tmp_path)
    assert (ours == theirs).all()
    assert len(set(ours.tolist())) == 2


def test_rust_to_python_frozenlake_through_the_conversion(port_policy_bin, utree_bin, tmp_path):
    path = tmp_path / "lake.json"
    run([port_policy_bin, "--env", "frozenlake", "--method", "sarsa", "--episodes", "2000", "--out", path])
    env = gym.make("FrozenLake8x8-v1")
    # Gymnasium's state index is not the port's (row, col).
    with pytest.raises(utree.SpecMismatchError, match="2 features but the environment has 1"):
        utree.load(path, env)
    policy = utree.load(path, env, observation=utree.conversions.frozen_lake_8x8)
    states = np.arange(64)
    ours, _ = policy.predict(states)
    cells = np.array([utree.conversions.frozen_lake_8x8(s) for s in states])
    theirs = utree_act(utree_bin, path, cells, tmp_path)
    assert (ours == theirs).all()
    assert policy.predict(9)[0] == ours[9]
    assert utree.conversions.cell_index(8)(cells[9]) == 9


def test_the_names_are_checked_only_where_both_sides_have_them(port_policy_bin, tmp_path):
    path = tmp_path / "port.json"
    run([port_policy_bin, "--env", "cartpole", "--method", "sarsa", "--episodes", "10", "--out", path])
    env = gym.make("CartPole-v1")
    utree.load(path, env, bounds=BOUNDS)  # no names given: not compared
    with pytest.raises(utree.SpecMismatchError, match="feature 0 is `x` in the file but `pos`"):
        utree.load(path, env, bounds=BOUNDS, feature_names=["pos", "x_dot", "theta", "theta_dot"])
    with pytest.raises(utree.SpecMismatchError, match="2 actions but the environment has 3"):
        utree.load(path, gym.make("Acrobot-v1"), observation=lambda o: o[:4])


def test_a_file_that_is_not_a_policy_is_a_clear_error(tmp_path):
    p = tmp_path / "bad.json"
    p.write_text("{}")
    with pytest.raises(ValueError, match="cannot load"):
        utree.load(p)
    with pytest.raises(FileNotFoundError):
        utree.load(tmp_path / "missing.json")


def test_python_to_rust_load_for_the_ports_spec(port_policy_bin, tmp_path):
    # Learned on Gymnasium's CartPole-v1 with the port's whole spec (names,
    # units, bounds, actions), the file loads with FrozenTree::load_for for
    # the Rust port and plays it.
    env = gym.make("CartPole-v1")
    agent = utree.UTree(env.observation_space, env.action_space, **utree.conversions.CARTPOLE_PORT).learn(env, 300)
    path = tmp_path / "gym.json"
    agent.save(path)
    on_port = float(run([port_policy_bin, "--env", "cartpole", "--load", path]))
    in_gym = evaluate(agent.freeze(), env, episodes=100)
    assert on_port > 60 and in_gym > 60, (on_port, in_gym)
    # Without the port's names and units, load_for names the difference.
    bare = utree.UTree(env.observation_space, env.action_space, bounds=BOUNDS).learn(env, 5)
    bare.save(path)
    out = subprocess.run([str(port_policy_bin), "--env", "cartpole", "--load", str(path)], capture_output=True, text=True)
    assert out.returncode != 0 and "feature 0 is `x` in the file but" not in out.stderr and "`obs[0]`" in out.stderr, out.stderr


def test_a_file_rewritten_by_pythons_json_still_loads(utree_bin, tmp_path):
    # The checksum is over the file's canonical form: json.load then
    # json.dump (other spacing, Python's float spelling) keeps it valid.
    import json

    env = gym.make("CartPole-v1")
    agent = utree.UTree(env.observation_space, env.action_space, bounds=BOUNDS).learn(env, 100)
    path, rewritten = tmp_path / "policy.json", tmp_path / "rewritten.json"
    agent.save(path)
    rewritten.write_text(json.dumps(json.loads(path.read_text()), indent=2))
    assert rewritten.read_text() != path.read_text()
    obs = cartpole_observations(np.random.default_rng(9))[:500]
    ours, _ = utree.load(rewritten, env, bounds=BOUNDS).predict(obs)
    assert (ours == agent.predict(obs)[0]).all()
    assert (utree_act(utree_bin, rewritten, obs, tmp_path) == ours).all()
    # An edit is still refused.
    data = json.loads(path.read_text())
    data["header"]["spec"]["features"][0]["kind"]["Continuous"]["high"] = 9.0
    rewritten.write_text(json.dumps(data))
    with pytest.raises(ValueError, match="checksum"):
        utree.load(rewritten)
