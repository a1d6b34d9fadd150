"""The file format against its JSON Schema (docs/format.schema.json): the
committed example files of every kind and layout, and files of every kind
written by every learner, in Python and by the Rust port_policy example.
(conftest.py validates every file the other tests save, too.)"""

from __future__ import annotations

import json

import gymnasium as gym
import pytest

import utree
from conftest import ROOT, VALIDATED, run, validate_file

LEARNERS = [("sands", "unbiased"), ("smgr", "unbiased"), ("ks", "biased"), ("ks", "unbiased"), ("igr", "biased"), ("igr", "unbiased"), ("cqi", "unbiased"), ("sarsa", None)]


def test_the_committed_examples_fit_the_schema():
    files = sorted((ROOT / "tests" / "fixtures").glob("v*/*.json"))
    kinds = set()
    for f in files:
        text = f.read_text()
        validate_file(text, str(f))
        h = json.loads(text)["header"]
        kinds.add((h["format"], h["kind"]))
    kinds_all = {"frozen-tree", "frozen-table", "tree-checkpoint", "table-checkpoint"}
    assert kinds == {(v, k) for v in (6, 7) for k in kinds_all}, kinds
    assert len(files) >= 9


@pytest.mark.parametrize("env_id", ["CartPole-v1", "FrozenLake-v1"])
def test_every_learner_writes_files_that_fit_the_schema(env_id):
    env = gym.make(env_id)
    kw = dict(bounds=utree.conversions.CARTPOLE_BOUNDS) if env_id.startswith("CartPole") else {}
    for method, store in LEARNERS:
        if method == "sarsa":
            agent = utree.Sarsa(env.observation_space, env.action_space, **kw)
        else:
            agent = utree.UTree(env.observation_space, env.action_space, method=method, store=store, **kw)
        agent.learn(env, 30)
        validate_file(agent.freeze().to_json(), f"{env_id} {method} {store} frozen")
        checkpoint = agent.checkpoint()
        validate_file(checkpoint, f"{env_id} {method} {store} checkpoint")
        # A checkpoint loads as its greedy policy, and that file fits too.
        validate_file(utree.loads(checkpoint).to_json(), f"{env_id} {method} {store} checkpoint frozen")


def test_files_written_in_rust_fit_the_schema(port_policy_bin, tmp_path):
    for env, method in [("cartpole", "sands"), ("cartpole", "sarsa"), ("frozenlake", "smgr"), ("cliffwalking", "cqi")]:
        path = tmp_path / f"{env}-{method}.json"
        run([port_policy_bin, "--env", env, "--method", method, "--episodes", "50", "--out", path])
        validate_file(path.read_text(), str(path))


def test_the_schema_refuses_what_it_should():
    import jsonschema

    good = json.loads((ROOT / "tests" / "fixtures" / "v7" / "frozen-tree.json").read_text())
    validator = jsonschema.Draft202012Validator(json.loads((ROOT / "docs" / "format.schema.json").read_text()))
    assert not list(validator.iter_errors(good))
    for path, value in [
        (("body", "data", "greedy"), [-1]),
        (("body", "data", "nodes"), [{"Split": {"feature": 0}}]),
        (("body", "data", "mode"), {"kind": "softmax", "tau": 0}),
        (("header", "format"), 5),
        (("header", "spec", "features"), []),
        (("body", "kind"), "frozen-table"),
    ]:
        bad = json.loads(json.dumps(good))
        node = bad
        for key in path[:-1]:
            node = node[key]
        node[path[-1]] = value
        assert list(validator.iter_errors(bad)), path


def test_report_the_count():
    # Runs last in this file: how many files were validated so far.
    assert len(VALIDATED) >= 9 + 2 * 3 * len(LEARNERS) + 4
    print(f"\n{len(VALIDATED)} files validated against docs/format.schema.json")
