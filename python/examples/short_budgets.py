"""Flat SARSA, SANDS and SMGR on Gymnasium's own classic envs at short
budgets, with the library's defaults: the figures behind the bars of
``tests/test_learning.py`` (docs/python.md).

    python python/examples/short_budgets.py [ENV_ID ...]

Each run learns from one seed, then its frozen greedy policy plays 50
episodes from ``env.reset(seed=10_000 + i)``; the table gives the mean
return per seed and the learned size (leaves of a tree, visited cells of
the table).
"""

import sys
import time

import gymnasium as gym
import numpy as np

import utree

TASKS = {
    "CartPole-v1": (dict(bounds=utree.conversions.CARTPOLE_BOUNDS), 300),
    "Acrobot-v1": ({}, 200),
    "MountainCar-v0": ({}, 500),
    "Taxi-v4": ({}, 2000),
    "FrozenLake-v1": ({}, 2000),
}


def evaluate(policy, env, episodes=50, seed=10_000):
    returns = []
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


def main(ids):
    print("| env | episodes | method | greedy return, seeds 1-3 | mean | size | s per run |")
    print("|---|---|---|---|---|---|---|")
    for env_id in ids:
        kw, episodes = TASKS[env_id]
        env = gym.make(env_id)
        for method in ("sarsa", "sands", "smgr"):
            scores, sizes, seconds = [], [], []
            for seed in (1, 2, 3):
                t = time.perf_counter()
                if method == "sarsa":
                    agent = utree.Sarsa(env.observation_space, env.action_space, seed=seed, **kw)
                else:
                    agent = utree.UTree(env.observation_space, env.action_space, method=method, seed=seed, **kw)
                agent.learn(env, episodes)
                seconds.append(time.perf_counter() - t)
                scores.append(evaluate(agent.freeze(), env))
                sizes.append(agent.stats()["leaves"])
            per_seed = " / ".join(f"{s:.2f}" for s in scores)
            print(f"| {env_id} | {episodes} | {method} | {per_seed} | {np.mean(scores):.2f} | {min(sizes)}-{max(sizes)} | {np.mean(seconds):.1f} |", flush=True)


if __name__ == "__main__":
    main(sys.argv[1:] or list(TASKS))
