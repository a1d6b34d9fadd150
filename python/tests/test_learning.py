"""Learning on Gymnasium's own envs, short budgets. Each test asserts what
the library achieves on the task today, beyond the random policy (whose
greedy-evaluation figure is in each test's comment): the trees where they
learn, flat SARSA where they do not yet (MountainCar, FrozenLake's SANDS,
Taxi). Raise the bars as the trees improve (docs/python.md)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import utree
from conftest import evaluate

SEEDS = (1, 2, 3)


def mean_greedy(make_agent, env_id: str, episodes: int, **env_kw) -> tuple:
    env = gym.make(env_id, **env_kw)
    scores, leaves = [], []
    for seed in SEEDS:
        agent = make_agent(env, seed)
        agent.learn(env, episodes)
        scores.append(evaluate(agent.freeze(), env))
        leaves.append(agent.stats()["leaves"])
    return float(np.mean(scores)), leaves


def test_cartpole_sands_learns_with_a_small_tree():
    # Random policy: about 22 steps.
    score, leaves = mean_greedy(
        lambda env, s: utree.UTree(env.observation_space, env.action_space, seed=s, bounds=utree.conversions.CARTPOLE_BOUNDS),
        "CartPole-v1",
        300,
    )
    assert score > 60, score
    assert max(leaves) < 1000, leaves


def test_acrobot_sands_learns():
    # Random policy: about -500 (the time limit).
    score, _ = mean_greedy(lambda env, s: utree.UTree(env.observation_space, env.action_space, seed=s), "Acrobot-v1", 200)
    assert score > -300, score


def test_mountaincar_sarsa_learns():
    # Random policy: -200. The trees stay at one leaf on this budget.
    score, _ = mean_greedy(lambda env, s: utree.Sarsa(env.observation_space, env.action_space, seed=s), "MountainCar-v0", 500)
    assert score > -190, score


def test_taxi():
    # Random policy: about -770. Flat SARSA learns the task; SANDS only
    # stops making illegal moves on this budget.
    score, leaves = mean_greedy(lambda env, s: utree.Sarsa(env.observation_space, env.action_space, seed=s), "Taxi-v4", 2000)
    assert score > -100, score
    env = gym.make("Taxi-v4")
    tree = utree.UTree(env.observation_space, env.action_space, seed=1).learn(env, 2000)
    assert evaluate(tree.freeze(), env) >= -200
    assert tree.stats()["leaves"] < 500


def test_frozenlake_sarsa_and_smgr_learn():
    # Random policy: about 0.015 success on the slippery 4 x 4 lake.
    sarsa, _ = mean_greedy(lambda env, s: utree.Sarsa(env.observation_space, env.action_space, seed=s), "FrozenLake-v1", 2000)
    assert sarsa > 0.4, sarsa
    smgr, _ = mean_greedy(lambda env, s: utree.UTree(env.observation_space, env.action_space, method="smgr", seed=s), "FrozenLake-v1", 2000)
    assert smgr > 0.3, smgr


# Gymnasium warns that the old versions are out of date before it refuses them.
@pytest.mark.filterwarnings("ignore:.*is out of date:DeprecationWarning")
def test_the_old_ids_are_refused_by_gymnasium():
    for old in ("Taxi-v3", "CliffWalking-v0"):
        with pytest.raises(gym.error.Error):
            gym.make(old)
