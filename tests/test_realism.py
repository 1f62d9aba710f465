"""Sensor noise, encoder quantisation, action delay and parameter randomisation.

All of them live inside the compiled step and draw from the env's seeded RNG, so: the
same seed gives the same episode bit for bit (whatever came before), the single env
equals the vector env row by row, and the statistics are the ones asked for.
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import diffdrive_gym  # noqa: F401
from diffdrive_gym.engine.slots import MEM_DELAY
from diffdrive_gym.simulation.layout import PARAMETER_NAMES, S_PHI1_DOT, S_PHI2_DOT
from diffdrive_gym.tasks import DiffDriveLineEnv, DiffDriveLineVectorEnv
from diffdrive_gym.tasks.tracking.task import CROSS_TRACK_SCALE, CURRENT_SCALE, LOW_COST_ROBOT

RANDOMIZED = "DiffDriveLineRandomized-v1"
AT_REST = {"motor_constants": (1.0, 1.0), "initial_pose": (0.0, 0.3, 0.1)}


def rollout(env, seed: int, n_steps: int, options=None) -> tuple[np.ndarray, np.ndarray]:
    """(observations (n + 1, n_obs), rewards (n,)) under a fixed wavy action sequence."""
    obs, _ = env.reset(seed=seed, options=options)
    observations, rewards = [obs], []
    for t in range(n_steps):
        action = np.array([0.5 + 0.3 * math.sin(0.3 * t), 0.5 - 0.2 * math.cos(0.2 * t)],
                          np.float32)
        obs, reward, terminated, truncated, _ = env.step(action)
        observations.append(obs)
        rewards.append(reward)
        if terminated or truncated:
            break
    return np.array(observations), np.array(rewards)


def test_same_seed_same_randomized_episode_whatever_came_before() -> None:
    fresh = rollout(gym.make(RANDOMIZED), seed=11, n_steps=120)
    used = gym.make(RANDOMIZED)
    for seed in (1, 2, 3):
        rollout(used, seed=seed, n_steps=30, options=AT_REST if seed == 2 else None)
    again = rollout(used, seed=11, n_steps=120)
    for a, b in zip(fresh, again, strict=True):
        np.testing.assert_array_equal(a, b)
    other = rollout(gym.make(RANDOMIZED), seed=12, n_steps=120)
    assert not np.array_equal(fresh[0][:5], other[0][:5])


def test_single_env_equals_the_vector_env_row_by_row() -> None:
    n, seed, steps = 3, 40, 60
    venv = gym.make_vec(RANDOMIZED, num_envs=n, vectorization_mode="vector_entry_point")
    obs, _ = venv.reset(seed=seed)
    vector_obs = [obs]
    for t in range(steps):
        action = np.array([0.5 + 0.3 * math.sin(0.3 * t), 0.5 - 0.2 * math.cos(0.2 * t)],
                          np.float32)
        obs, *_ = venv.step(np.tile(action, (n, 1)))
        vector_obs.append(obs)
    vector_obs = np.array(vector_obs)
    for i in range(n):
        single, _ = rollout(gym.make(RANDOMIZED), seed=seed + i, n_steps=steps)
        np.testing.assert_array_equal(vector_obs[:len(single), i], single)


def test_drawn_parameters_lie_within_their_ranges_and_spread() -> None:
    venv = DiffDriveLineVectorEnv(64, **LOW_COST_ROBOT)
    venv.reset(seed=0)
    params = venv.batch.params
    for name, (lo, hi) in LOW_COST_ROBOT["param_ranges"].items():
        column = params[:, PARAMETER_NAMES.index(name)]
        assert np.all((column >= lo) & (column <= hi)), name
        assert column.std() > 0.2 * (hi - lo) / math.sqrt(12), f"{name} barely varies"
    delays = venv.batch.memory[:, MEM_DELAY]
    assert set(np.unique(delays)) == {0.0, 1.0}
    substeps = venv.batch.n_substeps
    for _ in range(3):
        venv.reset()
    assert venv.batch.n_substeps == substeps, "fixed from the worst corner when made"


@pytest.mark.parametrize("quantity, std, decode", [
    ("cross_track_error", 0.02, lambda obs, info: obs[0] * CROSS_TRACK_SCALE
     - info["cross_track_error"]),
    ("currents", 1.5, lambda obs, info: obs[7] * CURRENT_SCALE),
    ("wheel_rates", 0.2, lambda obs, info: obs[5] * (2.0 / 0.15)),
])
def test_noise_has_the_requested_statistics(quantity: str, std: float, decode) -> None:
    """At rest (zero volts) the true currents and wheel rates are exactly 0, so each
    measurement minus the truth is one noise sample."""
    env = DiffDriveLineEnv(observation_noise={quantity: std})
    obs, info = env.reset(seed=5, options=AT_REST)
    samples = [decode(obs, info)]
    for _ in range(3000):
        obs, _, _, _, info = env.step(np.zeros(2, np.float32))
        samples.append(decode(obs, info))
    samples = np.array(samples)
    n = len(samples)
    assert abs(samples.mean()) < 4.0 * std / math.sqrt(n)
    assert abs(samples.std() / std - 1.0) < 4.0 / math.sqrt(2 * n) + 1e-3  # float32 obs


def test_the_integral_and_speed_come_from_the_measurements() -> None:
    noisy = DiffDriveLineEnv(observation_noise={"cross_track_error": 0.05, "wheel_rates": 0.5})
    clean = DiffDriveLineEnv()
    a, _ = rollout(noisy, seed=3, n_steps=40)
    b, _ = rollout(clean, seed=3, n_steps=40)
    np.testing.assert_array_equal(a[:, 9:11], b[:, 9:11])  # commanded actions: same
    assert np.abs(a[:, 11] - b[:, 11]).max() > 1e-3, "integral of the measured error"
    assert np.abs(a[:, 3] - b[:, 3]).max() > 1e-3, "speed from the measured wheel rates"
    # the true errors, reward and physics do not see the noise
    _, reward_noisy = rollout(noisy, seed=3, n_steps=40)
    _, reward_clean = rollout(clean, seed=3, n_steps=40)
    np.testing.assert_array_equal(reward_noisy, reward_clean)


@pytest.mark.parametrize("delay", [1, 2, 3])
def test_a_delayed_action_moves_the_robot_exactly_k_steps_later(delay: int) -> None:
    delayed, direct = DiffDriveLineEnv(action_delay=delay), DiffDriveLineEnv()
    delayed.reset(seed=0, options=AT_REST)
    direct.reset(seed=0, options=AT_REST)
    rng = np.random.default_rng(1)
    commands = rng.uniform(-1, 1, (50, 2)).astype(np.float32)
    shifted = np.vstack([np.zeros((delay, 2), np.float32), commands])
    for t in range(50):
        obs, *_ = delayed.step(commands[t])
        direct.step(shifted[t])
        np.testing.assert_array_equal(delayed.batch.states, direct.batch.states)
        np.testing.assert_array_equal(obs[9:11], commands[t])  # reports what was commanded


def test_encoder_rates_are_whole_counts_per_control_step() -> None:
    ticks = 512
    env = DiffDriveLineEnv(encoder_resolution=ticks)
    env.reset(seed=0, options=AT_REST)
    true_rates, measured = [], []
    for _ in range(40):
        obs, *_ = env.step(np.array([0.6, 0.4], np.float32))
        true_rates.append(env.batch.states[0, [S_PHI1_DOT, S_PHI2_DOT]].copy())
        measured.append(obs[5:7].astype(np.float64) * (2.0 / 0.15))
    counts = np.array(measured) * 0.05 * ticks / (2 * math.pi)
    np.testing.assert_allclose(counts, np.round(counts), atol=1e-3)
    assert np.abs(np.array(measured) - np.array(true_rates))[10:].max() \
        < 2 * math.pi / ticks / 0.05 + 0.5


@pytest.mark.parametrize("kwargs, match", [
    ({"observation_noise": {"cross_track_error": -0.1}}, r"observation_noise\['cross_track"),
    ({"observation_noise": {"cross_track_error": math.nan}}, "observation_noise"),
    ({"observation_noise": {"lidar": 0.1}}, "unknown quantities"),
    ({"action_delay": 1.5}, "action_delay"),
    ({"action_delay": -1}, "action_delay"),
    ({"action_delay": (2, 1)}, "lo <= hi"),
    ({"encoder_resolution": 0.5}, "encoder_resolution"),
    ({"param_ranges": {"mass": (1.0, 2.0)}}, "unknown field"),
    ({"param_ranges": {"m_b": (60.0, 40.0)}}, "lo <= hi"),
    ({"param_ranges": {"m_b": (-10.0, 40.0)}}, "invalid robot"),
    ({"param_ranges": {"K1": (0.9, 1.1)}}, "motor_constant_range"),
])
def test_bad_realism_settings_raise(kwargs: dict, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        DiffDriveLineEnv(**kwargs)
