"""A policy learned on a Rust port scores the same in Gymnasium's own env.

For each classic task, flat SARSA and SANDS learn on the port with the
library's defaults at the suite's budget (the ``port_policy`` example, seeds
1-3); each frozen policy then plays 100 greedy episodes on the port and 100
in Gymnasium's env through the conversions of ``utree.conversions``, and
the table compares the two means against the 95% CI of the difference.

    cargo build --release --examples
    python python/examples/ports_vs_gymnasium.py [--bin target/release/examples/port_policy] [TASK ...]
"""

import argparse
import subprocess
import tempfile
from pathlib import Path

import gymnasium as gym
import numpy as np

import utree
from utree._utree import Port

TASKS = {
    # task: (Gymnasium id, make kwargs, load kwargs)
    "cartpole": ("CartPole-v1", {}, dict(bounds=utree.conversions.CARTPOLE_BOUNDS)),
    "mountaincar": ("MountainCar-v0", {}, {}),
    "acrobot": ("Acrobot-v1", {}, {}),
    "cliffwalking": ("CliffWalking-v1", {"max_episode_steps": 500}, dict(observation=utree.conversions.cliff_walking)),
    "frozenlake": ("FrozenLake8x8-v1", {}, dict(observation=utree.conversions.frozen_lake_8x8)),
}


def play_port(policy, name, episodes, seed):
    port, returns = Port(name, seed=seed), []
    for _ in range(episodes):
        obs, total = port.reset(), 0.0
        while True:
            obs, r, term, trunc, _ = port.step(int(policy.predict(np.array(obs))[0]))
            total += r
            if term or trunc:
                break
        returns.append(total)
    return np.array(returns)


def play_gym(policy, env, episodes, seed):
    returns = []
    for i in range(episodes):
        obs, _ = env.reset(seed=seed + i)
        total = 0.0
        while True:
            obs, r, term, trunc, _ = env.step(policy.predict(obs)[0])
            total += float(r)
            if term or trunc:
                break
        returns.append(total)
    return np.array(returns)


def ci95(a, b):
    """Half-width of the 95% CI of mean(a) - mean(b), independent samples."""
    return 1.96 * np.sqrt(a.var(ddof=1) / len(a) + b.var(ddof=1) / len(b))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("tasks", nargs="*", default=list(TASKS))
    ap.add_argument("--bin", default="target/release/examples/port_policy")
    ap.add_argument("--episodes", type=int, default=100)
    args = ap.parse_args()
    print("| task | method | seed | port | Gymnasium | difference ± 95% CI | within |")
    print("|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for task in args.tasks:
            env_id, make_kw, load_kw = TASKS[task]
            env = gym.make(env_id, **make_kw)
            for method in ("sarsa", "sands"):
                for seed in (1, 2, 3):
                    path = Path(tmp) / f"{task}-{method}-{seed}.json"
                    subprocess.run([args.bin, "--env", task, "--method", method, "--seed", str(seed), "--out", str(path)], check=True, capture_output=True)
                    on_port = play_port(utree.load(path), task, args.episodes, 1000 + seed)
                    in_gym = play_gym(utree.load(path, env, **load_kw), env, args.episodes, 1000 + seed)
                    d, h = on_port.mean() - in_gym.mean(), ci95(on_port, in_gym)
                    within = "yes" if abs(d) <= h or d == 0 else "no"
                    print(f"| {task} | {method} | {seed} | {on_port.mean():.2f} | {in_gym.mean():.2f} | {d:+.2f} ± {h:.2f} | {within} |", flush=True)


if __name__ == "__main__":
    main()
