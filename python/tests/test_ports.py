"""utree's Rust ports of the classic tasks stepped beside Gymnasium's own
envs, from the same state with the same actions: the same observations
(to float32, as Gymnasium returns them), states, rewards, terminations and
time limits. The differences by design (docs/rules/classic.md) are named
where they show: the grids' (row, col) observation against a state index,
the 500-step cut of CliffWalking (Gymnasium has none), CartPole's nominal
velocity bounds (a spec matter: no step shows it; docs/python.md)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from utree import conversions
from utree._utree import Port


def close(ours, theirs, what, where, tol):
    np.testing.assert_allclose(
        np.asarray(ours, dtype=np.float64), np.asarray(theirs, dtype=np.float64), rtol=tol, atol=tol, err_msg=f"{what} at {where}"
    )


def step_by_step(env_id, name, policy, episodes, **make_kw):
    """Gymnasium's episodes, and before each of their steps the port set to
    Gymnasium's state and stepped with the same action: one step of the
    dynamics compared at a time (over a whole episode the two would drift
    apart by rounding, which chaotic dynamics grow: numpy's sin and cos and
    the platform's libm may differ in the last bit). Returns the steps
    compared and how the episodes ended."""
    env = gym.make(env_id, **make_kw)
    port = Port(name)
    rng = np.random.default_rng(0)
    steps, ends = 0, {"terminated": 0, "truncated": 0}
    for ep in range(episodes):
        obs, _ = env.reset(seed=ep)
        port.set_state([float(v) for v in env.unwrapped.state])
        close(port.observation(), obs, "the start", ep, 1e-6)
        while True:
            a = policy(obs, rng)
            port.set_state([float(v) for v in env.unwrapped.state])
            obs, r, term, trunc, _ = env.step(a)
            p_obs, p_r, p_term, _, _ = port.step(int(a))
            steps += 1
            where = f"episode {ep} step {steps}"
            close(port.state(), env.unwrapped.state, "the state", where, 1e-12)
            close(p_obs, obs, "the observation", where, 1e-6)
            assert (p_r, p_term) == (float(r), term), (where, p_r, r, p_term, term)
            if term or trunc:
                ends["terminated" if term else "truncated"] += 1
                break
    return steps, ends


def lengths(step, policy, episodes, seed=0):
    """``(length, terminated, truncated)`` of each episode of ``step`` alone."""
    rng = np.random.default_rng(seed)
    out = []
    for ep in range(episodes):
        obs = step(None, ep)
        n = 0
        while True:
            obs, term, trunc = step(policy(obs, rng), ep)
            n += 1
            if term or trunc:
                out.append((n, term, trunc))
                break
    return out


def gym_lengths(env_id, policy, episodes, **kw):
    env = gym.make(env_id, **kw)

    def step(a, ep):
        if a is None:
            return env.reset(seed=ep)[0]
        obs, _, term, trunc, _ = env.step(a)
        return obs, term, trunc

    return lengths(step, policy, episodes)


def port_lengths(name, env_id, policy, episodes, obs_of=None):
    """The port alone from Gymnasium's start states, each acting on its own
    observations."""
    env, port = gym.make(env_id), Port(name)

    def step(a, ep):
        if a is None:
            obs, _ = env.reset(seed=ep)
            state = getattr(env.unwrapped, "state", None)
            port.set_state([float(v) for v in state] if state is not None else list(obs_of(obs)))
            return np.array(port.observation())
        obs, _, term, trunc, _ = port.step(int(a))
        return np.array(obs), term, trunc

    return lengths(step, policy, episodes)


def mixed(controller, n, p_random):
    def policy(obs, rng):
        return int(rng.integers(n)) if rng.random() < p_random else controller(obs)

    return policy


def balance(obs):
    """The 4-leaf tree that holds CartPole for 500 steps."""
    theta, theta_dot = obs[2], obs[3]
    if theta_dot <= 0:
        return 0 if theta <= 0.03 else 1
    return 0 if theta <= -0.03 else 1


def pump(obs):
    """MountainCar: push the way the car moves (reaches the goal)."""
    return 2 if obs[1] >= 0 else 0


def test_cartpole_v1():
    n, ends = step_by_step("CartPole-v1", "cartpole", mixed(balance, 2, 0.3), 20)
    assert ends["terminated"] > 0 and n > 1000
    # The time limit: the balancing tree reaches it in both, at 500 steps.
    assert gym_lengths("CartPole-v1", mixed(balance, 2, 0.0), 3) == [(500, False, True)] * 3
    assert port_lengths("cartpole", "CartPole-v1", mixed(balance, 2, 0.0), 3) == [(500, False, True)] * 3


def test_mountaincar_v0():
    n, ends = step_by_step("MountainCar-v0", "mountaincar", mixed(pump, 3, 0.2), 10)
    assert ends["terminated"] > 0  # the goal (a success in the port)
    n, ends = step_by_step("MountainCar-v0", "mountaincar", mixed(pump, 3, 1.0), 3)
    assert ends == {"terminated": 0, "truncated": 3} and n == 600
    assert port_lengths("mountaincar", "MountainCar-v0", mixed(pump, 3, 1.0), 3) == [(200, False, True)] * 3


def test_acrobot_v1():
    n, ends = step_by_step("Acrobot-v1", "acrobot", mixed(lambda o: 1, 3, 1.0), 4)
    assert n >= 4 * 100
    gym_ends = gym_lengths("Acrobot-v1", mixed(lambda o: 1, 3, 1.0), 3)
    assert all(trunc == (n == 500) for n, _, trunc in gym_ends)
    assert all(trunc == (n == 500) for n, _, trunc in port_lengths("acrobot", "Acrobot-v1", mixed(lambda o: 1, 3, 1.0), 3))


def safe_path(obs):
    """CliffWalking: up from the start, right along row 2, down at the end."""
    row, col = divmod(int(obs), 12)
    if col == 11:
        return 2
    if row == 3:
        return 0
    return 1 if row == 2 else 2


def grid_side_by_side(env_id, port, policy, episodes, ncol, **make_kw):
    """The grids have no drift: the port runs its own episodes beside
    Gymnasium's, compared at every step, time limits included."""
    env = gym.make(env_id, **make_kw)
    cell = conversions.grid_cell(ncol)
    rng = np.random.default_rng(0)
    ends = {"terminated": 0, "truncated": 0, "rewards": set()}
    for ep in range(episodes):
        obs, _ = env.reset(seed=ep)
        port.set_state(list(cell(obs)))
        while True:
            a = policy(obs, rng)
            obs, r, term, trunc, _ = env.step(a)
            p_obs, p_r, p_term, p_trunc, p_success = port.step(int(a))
            assert (list(p_obs), p_r, p_term, p_trunc) == (list(cell(obs)), float(r), term, trunc), (ep, a)
            ends["rewards"].add(p_r)
            if term or trunc:
                ends["terminated" if term else "truncated"] += 1
                break
    return ends


def test_cliffwalking_v1_observes_an_index_where_the_port_observes_row_and_col():
    # The port cuts an episode at 500 steps; Gymnasium's CliffWalking-v1 has
    # no time limit (a difference by design): the env is made with the
    # same cut here.
    assert gym.make("CliffWalking-v1").spec.max_episode_steps is None
    port = Port("cliffwalking")
    ends = grid_side_by_side("CliffWalking-v1", port, mixed(safe_path, 4, 0.3), 20, 12, max_episode_steps=500)
    # The goal and the cliff (-100, back to the start, not terminal) are met...
    assert ends["terminated"] > 0 and ends["rewards"] == {-1.0, -100.0}, ends
    # ... and the cut, by a random walk.
    ends = grid_side_by_side("CliffWalking-v1", port, mixed(safe_path, 4, 1.0), 3, 12, max_episode_steps=500)
    assert ends["truncated"] > 0, ends


def test_frozenlake8x8_deterministic_and_slippery():
    ends = grid_side_by_side("FrozenLake8x8-v1", Port("frozenlake", slippery=False), mixed(lambda o: 2, 4, 0.6), 40, 8, is_slippery=False)
    assert ends["terminated"] > 0
    # Slippery: the same outcomes from every cell and action as Gymnasium's
    # transition table (each 1/3: the way chosen and its two perpendiculars).
    env = gym.make("FrozenLake8x8-v1").unwrapped
    port = Port("frozenlake", slippery=True, seed=3)
    index = conversions.cell_index(8)
    for s in range(64):
        row, col = divmod(s, 8)
        if env.desc[row, col] in (b"H", b"G"):
            continue
        for a in range(4):
            theirs = {}
            for p, s2, _, _ in env.P[s][a]:
                theirs[s2] = theirs.get(s2, 0.0) + p
            seen = {}
            for _ in range(300):
                port.set_state([row, col])
                obs, r, term, _, _ = port.step(a)
                s2 = index(obs)
                seen[s2] = seen.get(s2, 0) + 1
                assert r == (1.0 if s2 == 63 else 0.0) and term == (env.desc[divmod(s2, 8)] in (b"H", b"G"))
            assert set(seen) == set(theirs), (s, a, seen, theirs)
            for s2, p in theirs.items():
                assert abs(seen[s2] / 300 - p) < 0.12, (s, a, s2, seen[s2], p)


def test_frozenlake_v1_is_4x4_with_its_own_limit():
    # FrozenLake-v1 is the 4 x 4 map cut at 100 steps; the port is the 8 x 8
    # map (FrozenLake8x8-v1), cut at 200 as there.
    assert gym.make("FrozenLake-v1").unwrapped.desc.shape == (4, 4)
    assert gym.make("FrozenLake8x8-v1").spec.max_episode_steps == 200
