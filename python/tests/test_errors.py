"""What a misbehaving env does to learn(): a clear error, the learner as
it was before the call; a Python exception propagates with its traceback;
Ctrl-C stops cleanly and keeps the episodes that ended."""

from __future__ import annotations

import _thread
import signal
import traceback

import gymnasium as gym
import numpy as np
import pytest

import utree

BOUNDS = utree.conversions.CARTPOLE_BOUNDS


class Faulty(gym.Wrapper):
    """CartPole that misbehaves at step ``at`` of its ``episode``-th episode."""

    def __init__(self, what: str, episode: int = 2, at: int = 5):
        super().__init__(gym.make("CartPole-v1"))
        self.what, self.episode, self.at = what, episode, at
        self.episodes, self.steps = -1, 0

    def reset(self, **kw):
        self.episodes += 1
        self.steps = 0
        return self.env.reset(**kw)

    def step(self, action):
        obs, r, term, trunc, info = self.env.step(action)
        self.steps += 1
        if self.episodes == self.episode and self.steps == self.at:
            if self.what == "nan":
                obs = obs.copy()
                obs[2] = np.nan
            elif self.what == "shape":
                obs = obs[:3]
            elif self.what == "reward":
                r = float("inf")
            elif self.what == "tuple":
                return obs, r, term, info
            elif self.what == "raise":
                raise_in_env()
        return obs, r, term, trunc, info


def raise_in_env():
    raise RuntimeError("the robot's arm is stuck")


def agent(seed: int = 1) -> "utree.UTree":
    env = gym.make("CartPole-v1")
    return utree.UTree(env.observation_space, env.action_space, seed=seed, bounds=BOUNDS, budget=20)


@pytest.mark.parametrize(
    "what, message",
    [
        ("nan", "feature 2 `obs\\[2\\]` is NaN; observations must be finite"),
        ("shape", "shape \\(3,\\)"),
        ("reward", "reward inf"),
        ("tuple", "must return \\(observation, reward, terminated, truncated, info\\)"),
    ],
)
def test_a_bad_env_gets_a_clear_error_and_the_learner_is_unchanged(what, message):
    good = gym.make("CartPole-v1")
    a = agent().learn(good, 3)
    before = a.checkpoint()
    with pytest.raises((ValueError, TypeError), match=message):
        a.learn(Faulty(what), 10)
    assert a.checkpoint() == before and a.episodes == 3
    # Still usable, and it learns on as if the failed call never happened.
    b = agent().learn(good, 3)
    a.learn(good, 4)
    b.learn(good, 4)
    assert a.checkpoint() == b.checkpoint()


def test_an_exception_in_step_propagates_with_its_traceback():
    a = agent()
    before = a.checkpoint() if a.episodes else None
    with pytest.raises(RuntimeError, match="arm is stuck") as info:
        a.learn(Faulty("raise"), 10)
    frames = [f.name for f in traceback.extract_tb(info.value.__traceback__)]
    assert "raise_in_env" in frames and "step" in frames
    assert a.episodes == 0 and before is None
    a.learn(gym.make("CartPole-v1"), 3)
    assert a.episodes == 3


class CtrlCAt(gym.Wrapper):
    """Presses Ctrl-C (SIGINT, as the terminal does) from inside its
    `steps`-th step: the signal arrives at a known point of the main
    thread, with no timer thread to race."""

    def __init__(self, env: gym.Env, steps: int) -> None:
        super().__init__(env)
        self.left = steps

    def step(self, action):
        self.left -= 1
        if self.left == 0:
            _thread.interrupt_main()
        return self.env.step(action)


def test_ctrl_c_stops_learn_cleanly():
    env = gym.make("CartPole-v1")
    a = utree.UTree(env.observation_space, env.action_space, bounds=BOUNDS, budget=100_000)
    # A process started in the background of a non-interactive shell
    # inherits SIGINT ignored, and Python then installs no handler, so that
    # `interrupt_main` would do nothing: install Python's own.
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with pytest.raises(KeyboardInterrupt):
            a.learn(CtrlCAt(env, 2_000), 100_000)
    finally:
        signal.signal(signal.SIGINT, previous)
    done = a.episodes
    assert 0 < done < 2_000
    # The agent is consistent: it saves, predicts and learns on.
    policy = a.freeze()
    assert policy.predict(env.reset(seed=0)[0])[0] in (0, 1)
    a.learn(env, 2)
    assert a.episodes == done + 2


def test_a_callback_sees_every_episode_and_stops_the_learning():
    env = gym.make("CartPole-v1")
    seen = []

    def cb(ep):
        seen.append(ep)
        return False if ep["episode"] == 4 else None

    a = agent()
    a.learn(env, 50, callback=cb)
    assert [e["episode"] for e in seen] == [0, 1, 2, 3, 4] and a.episodes == 5
    assert all(e["length"] >= 1 and e["return"] == e["length"] for e in seen)
    assert all(e["terminated"] != e["truncated"] for e in seen)
