"""Adding a term is a few lines outside the package: a kernel function and a term object.

This file is the worked example the README's "Extending" section points to.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import diffdrive_gym  # noqa: F401
from diffdrive_gym.engine.terms import ObservationTerm, RewardTerm, TerminationTerm
from diffdrive_gym.simulation.codegen import kernel
from diffdrive_gym.simulation.layout import P_R, P_W, S_PHI1_DOT, S_PHI2_DOT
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
