"""Adding a term is a few lines outside the package: a kernel function and a term object;
adding a reward term to a task, with its settings, is one file.

This file is the worked example the README's "Extending" section points to.
"""

from __future__ import annotations

import inspect
import math
from typing import ClassVar

import gymnasium as gym
import numpy as np
import pytest

import diffdrive_gym  # noqa: F401
from diffdrive_gym.engine import docs
from diffdrive_gym.engine.settings import FRACTION
from diffdrive_gym.engine.task import task_dataclass
from diffdrive_gym.engine.terms import ObservationTerm, RewardTerm, Setting, TerminationTerm
from diffdrive_gym.simulation.codegen import kernel
from diffdrive_gym.simulation.layout import P_R, P_W, S_PHI1_DOT, S_PHI2_DOT
from diffdrive_gym.tasks.line.env import DiffDriveLineEnv
from diffdrive_gym.tasks.line.task import LineTask
from diffdrive_gym.tasks.tracking.quantities import QTY_SPEED


@kernel()
def wheel_speed_difference(s, p, settings, quantities, memory, action, scale):
    """(v1 - v2) / scale, the two wheels' ground speeds apart (m/s / m/s)."""
    return p[P_R] * (s[S_PHI1_DOT] - s[S_PHI2_DOT]) / scale


@kernel()
def not_too_fast(s, p, settings, quantities, memory, action, limit):
    """1 when the forward speed exceeds limit (m/s), else 0: a penalty in [0, 1]."""
    return 1.0 if quantities[QTY_SPEED] > limit else 0.0


@kernel()
def turning_hard(s, p, settings, quantities, memory, action, limit):
    """abs(yaw rate) > limit (rad/s)."""
    return abs(p[P_R] / (2.0 * p[P_W]) * (s[S_PHI1_DOT] - s[S_PHI2_DOT])) > limit


EXTRA = dict(
    extra_observations=(ObservationTerm("wheel_speed_difference", wheel_speed_difference,
                                        {"scale": 0.5}, "(v1 - v2) / 0.5 m/s"),),
    extra_rewards=(RewardTerm("too_fast", not_too_fast, 0.5, "penalty", {"limit": 2.2}),),
    extra_terminations=(TerminationTerm("spinning", turning_hard, {"limit": 2.0}),),
)


def test_new_terms_appear_in_the_observation_info_and_termination_codes() -> None:
    env = gym.make("DiffDriveLine-v0", **EXTRA)
    plain = gym.make("DiffDriveLine-v0")
    assert env.observation_space.shape == (13,)
    assert env.unwrapped.observation_names[-1] == "wheel_speed_difference"
    assert env.unwrapped.reward_names[-1] == "too_fast"
    assert env.unwrapped.termination_reasons[-2:] == ("spinning", "non_finite_state")
    options = {"motor_constants": (1.0, 1.0), "initial_pose": (0.0, 0.0, 0.0)}
    env.reset(seed=0, options=options)
    plain.reset(seed=0, options=options)
    for _ in range(30):  # turning left, speeding up
        obs, reward, _, _, info = env.step(np.array([0.9, 0.6], np.float32))
        plain_obs, plain_reward, _, _, _ = plain.step(np.array([0.9, 0.6], np.float32))
        np.testing.assert_array_equal(obs[:12], plain_obs)  # the task's own terms unchanged
        state = env.unwrapped.batch.states[0]
        expected = 0.15 * (state[S_PHI1_DOT] - state[S_PHI2_DOT]) / 0.5
        assert obs[12] == pytest.approx(expected, rel=1e-6)
        assert info["reward_too_fast"] == float(info["speed"] > 2.2)
        assert reward == pytest.approx(plain_reward * (1.0 - 0.5 * info["reward_too_fast"]),
                                       rel=1e-12)
    spin = gym.make("DiffDriveLine-v0", **EXTRA)
    spin.reset(seed=0, options=options)
    for _ in range(40):
        _, _, terminated, _, info = spin.step(np.array([0.8, -0.8], np.float32))
        if terminated:
            break
    assert spin.unwrapped.termination_reasons[info["termination_reason"]] == "spinning"


def test_vector_env_takes_the_same_terms() -> None:
    venv = gym.make_vec("DiffDriveLine-v0", num_envs=3, **EXTRA)
    obs, infos = venv.reset(seed=1)
    assert obs.shape == (3, 13) and "reward_too_fast" in infos
    single = gym.make("DiffDriveLine-v0", **EXTRA)
    single_obs, _ = single.reset(seed=2)
    np.testing.assert_array_equal(obs[1], single_obs)


# A new reward term for one task is one file: this one. The kernel, its declaration (its
# weight and parameter are settings, with their checks and docs), and the task that lists
# it; the package is not edited. Inside the package it is the same three pieces in one
# file (``tasks/line/task.py`` for the line alone, ``tasks/tracking/terms.py`` for line
# and path).


@kernel()
def spin_penalty(s, p, settings, quantities, memory, action, scale):
    """1 - exp(-abs(yaw rate) / scale), scale rad/s: turning hard costs."""
    return 1.0 - math.exp(-abs(p[P_R] / (2.0 * p[P_W]) * (s[S_PHI1_DOT] - s[S_PHI2_DOT]))
                          / scale)


SPIN = RewardTerm("spin", spin_penalty,
                  Setting(0.2, "weight of the spin penalty", FRACTION), "penalty",
                  {"scale": Setting(1.0, "the spin penalty's yaw-rate scale", unit="rad/s")})


@task_dataclass
class SpinFreeLineTask(LineTask):
    """The line task with a spin penalty."""

    REWARD_TERMS: ClassVar = (*LineTask.REWARD_TERMS, SPIN)


def test_a_new_reward_term_for_one_task_is_one_file() -> None:
    """Its settings are the task's fields (checked, documented, settable between
    episodes), its value is in info and the MDP tables, and the reward uses it."""
    assert {"spin_weight", "spin_scale"} <= set(SpinFreeLineTask.EPISODE_SETTINGS)
    with pytest.raises(ValueError, match=r"spin_weight must be in \[0, 1\]"):
        SpinFreeLineTask(spin_weight=1.5)
    with pytest.raises(ValueError, match="spin_scale must be a finite number > 0"):
        SpinFreeLineTask(spin_scale=0.0)
    task = SpinFreeLineTask(spin_weight=0.3)
    assert "| ``spin`` | penalty | 0.3 |" in docs.reward_table(task)
    assert "| ``spin_weight`` | 0.3 |" in docs.settings_table(task)
    env, plain = DiffDriveLineEnv(task=task), DiffDriveLineEnv()
    assert env.reward_names[-1] == "spin" and "spin" not in plain.reward_names
    options = {"motor_constants": (1.0, 1.0), "initial_pose": (0.0, 0.0, 0.0)}
    for e in (env, plain):
        e.reset(seed=0, options=options)
    for k in range(20):
        if k == 10:
            env.spin_weight = 0.6  # an attribute, from the next step on
        _, reward, _, _, info = env.step(np.array([0.9, 0.5], np.float32))
        _, plain_reward, *_ = plain.step(np.array([0.9, 0.5], np.float32))
        state = env.batch.states[0]
        rate = 0.15 / 1.2 * (state[S_PHI1_DOT] - state[S_PHI2_DOT])
        assert info["reward_spin"] == pytest.approx(1.0 - math.exp(-abs(rate)), rel=1e-9)
        weight = 0.3 if k < 10 else 0.6
        assert reward == pytest.approx(plain_reward * (1.0 - weight * info["reward_spin"]),
                                       rel=1e-12)
    for definition in (spin_penalty, SPIN.function, SpinFreeLineTask):
        assert inspect.getsourcefile(definition) == __file__


def test_an_optional_term_is_fixed_when_the_env_is_made() -> None:
    """A weight may change between episodes, also to 0; an optional term whose weight was
    0 when the env was made does not exist, and switching it on later says what to do."""
    plain = DiffDriveLineEnv()
    assert "action_rate" not in plain.reward_names
    with pytest.raises(ValueError, match="make a new env with a weight > 0"):
        plain.set_task(action_rate_weight=0.5)
    assert plain.task.action_rate_weight == 0.0  # unchanged
    env, reference = DiffDriveLineEnv(action_rate_weight=0.5), DiffDriveLineEnv()
    env.action_rate_weight = 0.0  # compiled in: now weighs nothing
    for e in (env, reference):
        e.reset(seed=1)
    for k in range(10):
        action = np.array([0.7, 0.2] if k % 2 else [0.2, 0.7], np.float32)  # a rate > 0
        _, reward, *_, info = env.step(action)
        assert reward == reference.step(action)[1]
        assert info["reward_action_rate"] > 0.0  # still reported
    env.action_rate_weight = 0.25
    _, reward, *_, info = env.step(np.array([0.1, 0.9], np.float32))
    assert info["reward_action_rate"] > 0.0


@pytest.mark.parametrize("env_id", sorted(i for i in gym.registry if i.startswith("DiffDrive")))
def test_every_tasks_agent_decoder_pickles(env_id: str) -> None:
    """Agents hold their task's decoder; a checkpoint pickles the training env with the
    agents inside it (the residual's LQRs), so a decoder must pickle and decode alike."""
    import pickle

    env = gym.make(env_id)
    inner = env.unwrapped
    decode = inner.task.decoder(inner.params)
    obs, _ = env.reset(seed=0)
    again = pickle.loads(pickle.dumps(decode))
    assert repr(again(obs)) == repr(decode(obs))
