"""The API's rules: determinism, budgets, the push-style loop, stats and
rules, and the spaces and parameters it refuses, with their messages."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces

import utree

BOUNDS = utree.conversions.CARTPOLE_BOUNDS


def cartpole_agent(seed: int = 1, **kw) -> "utree.UTree":
    env = gym.make("CartPole-v1")
    return utree.UTree(env.observation_space, env.action_space, seed=seed, bounds=BOUNDS, **kw)


def test_same_seed_same_tree_and_another_seed_another():
    env = gym.make("CartPole-v1")
    a = cartpole_agent(1).learn(env, 150)
    b = cartpole_agent(1).learn(env, 150)
    c = cartpole_agent(2).learn(env, 150)
    assert a.checkpoint() == b.checkpoint()
    assert a.freeze().to_json() == b.freeze().to_json()
    assert a.checkpoint() != c.checkpoint()


def test_held_exploration_is_an_option_and_stays_reproducible():
    env = gym.make("CartPole-v1")
    held = {"utree.epsilon.hold": 2.0}
    a = cartpole_agent(1, config=held).learn(env, 150)
    b = cartpole_agent(1, config=held).learn(env, 150)
    assert a.checkpoint() == b.checkpoint()
    assert a.checkpoint() != cartpole_agent(1).learn(env, 150).checkpoint()
    # The keyword is the same setting.
    assert cartpole_agent(1, hold=2).learn(env, 150).checkpoint() == a.checkpoint()
    table = utree.Sarsa(env.observation_space, env.action_space, bounds=BOUNDS, hold=2, budget=10)
    assert table.config()["sarsa"]["epsilon"]["hold"] == 2.0
    with pytest.raises(ValueError, match="hold"):
        cartpole_agent(1, hold=0.5).learn(env, 2)


def test_learning_in_parts_is_learning_at_once_with_a_budget():
    env = gym.make("CartPole-v1")
    whole = cartpole_agent(budget=120).learn(env, 120)
    parts = cartpole_agent(budget=120).learn(env, 50).learn(env, 70)
    assert whole.checkpoint() == parts.checkpoint()
    assert parts.episodes == 120


def test_push_style_loop_learns_what_learn_does():
    # Driving the agent by hand with the env's outputs, reset with the
    # seeds learn() would draw, is not learn(); but the loop runs, counts
    # its episodes, and its learner keeps learning after learn() too.
    env = gym.make("CartPole-v1")
    agent = cartpole_agent(budget=40).learn(env, 20)
    for ep in range(20):
        obs, _ = env.reset(seed=ep)
        action = agent.begin(obs)
        while True:
            obs, reward, terminated, truncated, _ = env.step(action)
            if terminated or truncated:
                figures = agent.end(reward, obs, truncated=truncated)
                break
            action = agent.step(reward, obs)
    assert figures["episode"] == 39 and agent.episodes == 40
    agent.learn(env, 5)
    assert agent.episodes == 45


def test_push_style_needs_a_budget_and_a_running_episode():
    env = gym.make("CartPole-v1")
    agent = cartpole_agent()
    obs, _ = env.reset(seed=0)
    with pytest.raises(RuntimeError, match="budget"):
        agent.begin(obs)
    agent = cartpole_agent(budget=10)
    with pytest.raises(ValueError, match="no episode is running"):
        agent.step(1.0, obs)
    agent.begin(obs)
    with pytest.raises(ValueError, match="an episode is running"):
        agent.begin(obs)
    with pytest.raises(RuntimeError, match="end\\(\\) or abandon\\(\\)"):
        agent.learn(env, 1)
    with pytest.raises(ValueError, match="finite"):
        agent.step(1.0, np.array([0.0, np.nan, 0.0, 0.0]))
    agent.abandon()
    agent.learn(env, 2)


def test_stats_rules_and_predict_shapes():
    env = gym.make("CartPole-v1")
    agent = cartpole_agent(feature_names=utree.conversions.CARTPOLE_NAMES).learn(env, 100)
    st = agent.stats()
    assert st["leaves"] >= 1 and st["episodes"] == 100 and st["method"] == "sands"
    assert set(st["splits"]) == {"x", "x_dot", "theta", "theta_dot"}
    assert sum(st["splits"].values()) == st["leaves"] - 1
    rules = agent.rules(top=3)
    assert 1 <= len(rules.strip().splitlines()) <= 3 and "->" in rules
    obs, _ = env.reset(seed=0)
    a, state = agent.predict(obs)
    assert isinstance(a, int) and state is None
    batch, _ = agent.predict(np.stack([obs] * 5))
    assert isinstance(batch, np.ndarray) and batch.dtype == np.int64 and batch.shape == (5,)
    assert (batch == a).all()
    assert agent.predict(list(obs.astype(float)))[0] == a
    with pytest.raises(ValueError, match="shape \\(3,\\)"):
        agent.predict(obs[:3])
    with pytest.raises(ValueError, match="greedy"):
        agent.predict(obs, deterministic=False)


def test_discrete_observations_are_ints_and_batches_are_arrays():
    env = gym.make("FrozenLake-v1")
    agent = utree.Sarsa(env.observation_space, env.action_space).learn(env, 50)
    a, _ = agent.predict(0)
    b, _ = agent.predict(np.arange(16))
    assert b.shape == (16,) and b[0] == a
    with pytest.raises(ValueError, match="outside|range"):
        agent.predict(16)
    with pytest.raises(ValueError, match="table, not a tree"):
        agent.rules()


def test_actions_of_a_discrete_space_with_a_start():
    obs_space = spaces.Box(0.0, 1.0, shape=(2,))
    agent = utree.UTree(obs_space, spaces.Discrete(3, start=-1), budget=5)
    a = agent.begin(np.array([0.5, 0.5], dtype=np.float32))
    assert a in (-1, 0, 1)


@pytest.mark.parametrize(
    "obs_space, act_space, message",
    [
        (spaces.Box(-1, 1, shape=(2,)), spaces.Box(-1, 1, shape=(1,)), "continuous action space"),
        (spaces.Box(0, 255, shape=(84, 84, 3), dtype=np.uint8), spaces.Discrete(2), "shape \\(84, 84, 3\\) is not supported"),
        (spaces.Dict({"a": spaces.Discrete(2)}), spaces.Discrete(2), "Dict observation space is not supported"),
        (spaces.Tuple((spaces.Discrete(2),)), spaces.Discrete(2), "Tuple observation space is not supported"),
        (spaces.Box(-1, 1, shape=(2,)), spaces.MultiDiscrete([2, 2]), "MultiDiscrete action space is not supported"),
    ],
)
def test_unsupported_spaces_are_refused(obs_space, act_space, message):
    with pytest.raises(utree.UnsupportedSpaceError, match=message):
        utree.UTree(obs_space, act_space)


def test_an_unbounded_dimension_needs_bounds_and_names_it():
    env = gym.make("CartPole-v1")
    with pytest.raises(ValueError, match="dimension 1 \\(`obs\\[1\\]`\\) is unbounded"):
        utree.UTree(env.observation_space, env.action_space)
    with pytest.raises(ValueError, match="dimension 1 \\(`x_dot`\\) is unbounded"):
        utree.UTree(env.observation_space, env.action_space, feature_names=utree.conversions.CARTPOLE_NAMES)
    with pytest.raises(ValueError, match="4 dimensions"):
        utree.UTree(env.observation_space, env.action_space, bounds=[(0, 1)])
    # None keeps the Box's own bound where it has one.
    utree.UTree(env.observation_space, env.action_space, bounds=[None, (-3, 3), None, (-3.5, 3.5)])


def test_multidiscrete_and_integer_boxes_are_discrete_features():
    agent = utree.UTree(spaces.MultiDiscrete([3, 4]), spaces.Discrete(2), budget=3)
    assert agent.begin(np.array([2, 3])) in (0, 1)
    with pytest.raises(ValueError, match="range|outside"):
        agent.step(0.0, np.array([3, 0]))
    agent = utree.Sarsa(spaces.Box(0, 5, shape=(2,), dtype=np.int64), spaces.Discrete(2), budget=3)
    assert agent.begin(np.array([5, 0])) in (0, 1)


@pytest.mark.parametrize(
    "kw, name",
    [
        (dict(alpha=1.5), "alpha"),
        (dict(gamma=1.5), "gamma"),
        (dict(gamma=-0.1), "gamma"),
        (dict(epsilon=2.0), "epsilon.start"),
        (dict(threshold=-1.0), "threshold"),
        (dict(config={"utree.capacity": 1}), "capacity"),
        (dict(config={"utree.alhpa": 0.1}), "alhpa"),
        (dict(config={"utree.alpha": "fast"}), "utree.alpha"),
        (dict(config={"utree.epsilon.hold": 1.0}), "epsilon.hold"),
        (dict(method="nope"), "method"),
        (dict(method="sands", store="biased"), "store"),
        (dict(store="heap"), "store"),
        (dict(seed=-1), "seed"),
        (dict(budget=0), "budget"),
    ],
)
def test_parameters_out_of_range_name_the_parameter(kw, name):
    env = gym.make("CartPole-v1")
    with pytest.raises(ValueError, match=f"`?{name}`?"):
        utree.UTree(env.observation_space, env.action_space, bounds=BOUNDS, **kw)


def test_sarsa_parameters_are_checked_too():
    env = gym.make("FrozenLake-v1")
    with pytest.raises(ValueError, match="`bins`"):
        utree.Sarsa(env.observation_space, env.action_space, bins=0)
    with pytest.raises(ValueError, match="`alpha`"):
        utree.Sarsa(env.observation_space, env.action_space, alpha=0.0)
    with pytest.raises(ValueError, match="`episodes`"):
        utree.Sarsa(env.observation_space, env.action_space).learn(env, 0)


def test_compare_against_sarsa():
    cmp = utree.compare(lambda seed: gym.make("FrozenLake-v1"), methods=("sarsa", "smgr"), seeds=range(1, 3), episodes=300, eval_episodes=20)
    methods = cmp.summary["methods"]
    assert set(methods) == {"sarsa", "smgr"} and methods["smgr"]["seeds"] == 2
    mean, ci = cmp.mean_ci("smgr", "greedy_return")
    assert 0.0 <= mean <= 1.0 and ci >= 0.0
    p = cmp.paired("smgr", "greedy_return")
    assert p["n"] == 2
    assert "SMGR" in cmp.table() and "SARSA" in str(cmp)
    assert len(cmp.runs) == 4
    with pytest.raises(ValueError, match="greedy_retrun"):
        cmp.mean_ci("smgr", "greedy_retrun")


def test_named_parameters_and_config_paths_reach_the_run_configuration():
    env = gym.make("Acrobot-v1")
    agent = utree.UTree(
        env.observation_space,
        env.action_space,
        gamma=0.99,
        alpha=0.2,
        epsilon=(0.3, 0.999, 0.01),
        max_leaves=50,
        config={"utree.split.min_side": 20, "utree.child_q": "SampleMean"},
    )
    agent.learn(env, 2)
    c = agent.config()
    u = c["utree"]
    assert (u["gamma"], u["alpha"], u["max_leaves"], u["child_q"]) == (0.99, 0.2, 50, "SampleMean")
    assert u["epsilon"] == {"start": 0.3, "decay": 0.999, "min": 0.01}
    assert u["split"]["min_side"] == 20 and c["method"] == "sands"
    table = utree.Sarsa(env.observation_space, env.action_space, bins=4, gamma=0.9).learn(env, 1).config()
    assert (table["sarsa"]["bins"], table["sarsa"]["gamma"]) == (4, 0.9)


def test_cqi_takes_the_tree_parameters_and_refuses_an_unused_copy():
    env = gym.make("CartPole-v1")
    agent = cartpole_agent(method="cqi", max_leaves=3).learn(env, 60)
    assert agent.stats()["leaves"] <= 3
    with pytest.raises(ValueError, match="cqi.gamma.*utree.gamma"):
        cartpole_agent(method="cqi", config={"cqi.gamma": 0.5}).learn(env, 2)
    # Its own option, traces (Watkins's Q(lambda)), is set in its section.
    traced = cartpole_agent(method="cqi", config={"cqi.lambda": 0.9}).learn(env, 20)
    assert traced.config()["cqi"]["lambda"] == 0.9
    with pytest.raises(ValueError, match="lambda"):
        cartpole_agent(method="cqi", config={"cqi.lambda": 2.0}).learn(env, 2)
