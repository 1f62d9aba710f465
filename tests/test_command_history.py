"""A policy's command history (``diffdrive_gym.integrations.command_history``): the SB3 wrapper that
training uses, the agent that runs the trained policy, and the training script's
``vec_env_wrapper`` (RL Zoo's key), against the env's own record of what was commanded.
"""

from __future__ import annotations

import json
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import torch
from policy_helpers import train_tiny
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import DummyVecEnv, VecMonitor, VecNormalize

from agents.ppo import PPOAgent, metadata_path, read_command_history, training_metadata
from diffdrive_gym.integrations.command_history import MAX_LENGTH, CommandBuffer
from diffdrive_gym.integrations.sb3 import CommandHistory, DiffDriveVecEnv
from diffdrive_gym.tasks import OBSERVATION_NAMES

REPO = Path(__file__).resolve().parents[1]
ENV_ID = "DiffDriveLine-v1"
N_OBS = len(OBSERVATION_NAMES)
PREVIOUS = [OBSERVATION_NAMES.index("previous_action_1"),
            OBSERVATION_NAMES.index("previous_action_2")]
SHORT = dict(max_cross_track=0.4, start_offset=0.3, max_heading_error=0.8, start_heading=0.3,
             max_episode_steps=9)


def commands(n_steps: int, n_envs: int, seed: int = 0) -> np.ndarray:
    """(n_steps, n_envs, 2) float32 actions, some beyond [-1, 1] (the env clips them)."""
    return np.random.default_rng(seed).uniform(-1.5, 1.5, (n_steps, n_envs, 2)).astype(
        np.float32)


def test_history_is_the_commands_before_the_previous_one_from_each_episode_start() -> None:
    """Input k of the history at step t is what the env's own previous-action observation
    reported k steps earlier, zero before the episode's first command; the observation
    itself is the wrapped env's, unchanged; episode ends and their terminal observations
    carry the ending episode's commands."""
    length, n_envs, n_steps = 3, 4, 40
    plain = DiffDriveVecEnv(n_envs, env_id=ENV_ID, **SHORT)
    wrapped = CommandHistory(DiffDriveVecEnv(n_envs, env_id=ENV_ID, **SHORT), length)
    assert wrapped.observation_space.shape == (N_OBS + 2 * length,)
    assert np.all(wrapped.observation_space.low[N_OBS:] == -1.0)
    plain.seed(7)
    wrapped.seed(7)
    obs, obs_h = plain.reset(), wrapped.reset()
    np.testing.assert_array_equal(obs_h[:, :N_OBS], obs)
    assert np.all(obs_h[:, N_OBS:] == 0.0)
    reported = [[] for _ in range(n_envs)]  # per env: previous-action obs since its start
    ends = 0
    for action in commands(n_steps, n_envs):
        obs, _, dones, infos = plain.step(action)
        obs_h, _, dones_h, infos_h = wrapped.step(action)
        np.testing.assert_array_equal(obs_h[:, :N_OBS], obs)
        np.testing.assert_array_equal(dones_h, dones)
        for j in range(n_envs):
            if dones[j]:
                ends += 1
                terminal = infos_h[j]["terminal_observation"]
                np.testing.assert_array_equal(terminal[:N_OBS], infos[j]["terminal_observation"])
                history = reported[j] + [infos[j]["terminal_observation"][PREVIOUS]]
                np.testing.assert_array_equal(terminal[N_OBS:], _expected(history, length))
                reported[j] = []
            else:
                reported[j].append(obs[j, PREVIOUS])
            np.testing.assert_array_equal(obs_h[j, N_OBS:], _expected(reported[j], length))
    assert ends >= n_envs  # the short episodes restarted in the run


def _expected(reported: list[np.ndarray], length: int) -> np.ndarray:
    """The history after the previous-action observations ``reported`` (oldest first)."""
    older = list(reversed(reported[:-1]))[:length]
    older += [np.zeros(2, np.float32)] * (length - len(older))
    return np.concatenate(older).astype(np.float32)


def test_env_method_reset_forgets_those_envs_commands() -> None:
    wrapped = CommandHistory(DiffDriveVecEnv(3, env_id=ENV_ID), 2)
    wrapped.seed(0)
    wrapped.reset()
    for action in commands(3, 3):
        obs, *_ = wrapped.step(action)
    assert np.all(obs[:, N_OBS:] != 0.0)
    wrapped.env_method("reset", indices=[1])
    obs, *_ = wrapped.step(commands(1, 3, seed=1)[0])
    assert np.all(obs[1, N_OBS:] == 0.0) and np.all(obs[[0, 2], N_OBS:] != 0.0)


def test_wrapper_works_on_dummy_vec_env_under_vec_normalize() -> None:
    """RL Zoo's stack: DummyVecEnv of gym.make envs, the wrapper, VecNormalize; PPO runs."""
    torch.set_num_threads(1)
    venv = VecNormalize(CommandHistory(VecMonitor(DummyVecEnv(
        [lambda: gym.make(ENV_ID, **SHORT)] * 2)), 2))
    model = PPO("MlpPolicy", venv, n_steps=32, batch_size=32, n_epochs=1, seed=0,
                device="cpu")
    model.learn(128)
    assert model.observation_space.shape == (N_OBS + 4,)
    assert venv.obs_rms.mean.shape == (N_OBS + 4,)


@pytest.mark.parametrize("bad", [0, -1, 2.5, MAX_LENGTH + 1, "3", True])
def test_bad_lengths_are_refused(bad) -> None:
    with pytest.raises(ValueError, match="length"):
        CommandHistory(DiffDriveVecEnv(1, env_id=ENV_ID), bad)
    with pytest.raises(ValueError, match="length"):
        CommandBuffer(1, bad)


def test_buffer_clips_and_shifts() -> None:
    buffer = CommandBuffer(2, 2)
    buffer.push([[2.0, -0.5], [0.1, 0.2]])
    buffer.push([[0.3, 0.4], [-3.0, 0.0]])
    buffer.push([[0.0, 0.0], [0.0, 0.0]])
    np.testing.assert_array_equal(buffer.older(), np.array(
        [[0.3, 0.4, 1.0, -0.5], [-1.0, 0.0, 0.1, 0.2]], np.float32))
    buffer.clear(np.array([True, False]))
    assert np.all(buffer.older()[0] == 0.0) and np.any(buffer.older()[1] != 0.0)


# ------------------------------------------------------------- training and the agent


@pytest.fixture(scope="module")
def history_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """train_ppo.train on a YAML entry with RL Zoo's vec_env_wrapper, a tiny budget."""
    return train_tiny(tmp_path_factory.mktemp("history"), ENV_ID,
                      "  vec_env_wrapper:\n    - diffdrive_gym.integrations.sb3.CommandHistory:\n"
                      "        length: 3\n")


def test_training_records_the_history_and_the_agent_keeps_it(history_run: Path) -> None:
    """The metadata says 3; PPOAgent on the plain env acts as SB3 does on the wrapped,
    normalised env (the same seeded episode, step by step)."""
    model_path = history_run / "model.zip"
    assert json.loads(metadata_path(model_path).read_text())["command_history"] == 3
    assert read_command_history(model_path) == 3
    agent = PPOAgent(gym.make(ENV_ID), model_path=model_path)
    assert agent.command_history == 3
    model = PPO.load(model_path, device="cpu")
    reference = VecNormalize.load(str(history_run / "vecnormalize.pkl"),
                                  CommandHistory(DiffDriveVecEnv(1, env_id=ENV_ID), 3))
    reference.training = False
    env = gym.make(ENV_ID)
    for episode in range(2):  # the second one checks that reset forgets the first
        obs, _ = env.reset(seed=11 + episode)
        reference.seed(11 + episode)
        reference_obs = reference.reset()
        agent.reset()
        for _ in range(30):
            expected, _ = model.predict(reference_obs, deterministic=True)
            action = agent.act(obs)
            np.testing.assert_allclose(action, np.clip(expected[0], -1, 1), atol=1e-6)
            obs, *_ = env.step(action)
            reference_obs, *_ = reference.step(expected)


def test_training_metadata_without_a_history_says_zero() -> None:
    venv = VecNormalize(DiffDriveVecEnv(1, env_id=ENV_ID))
    assert training_metadata(venv, ENV_ID)["command_history"] == 0
    assert training_metadata(CommandHistory(venv.venv, 2), ENV_ID)["command_history"] == 2


@pytest.mark.parametrize("bad, match", [
    ("nope.Wrapper", "not an importable"),
    ("diffdrive_gym.integrations.sb3.DiffDriveVecEnv.nothing", "not an importable"),
    ("numpy.ndarray", "not an importable"),
    ({"a.B": {}, "c.D": {}}, "must be"),
    (3, "must be"),
])
def test_bad_vec_env_wrappers_are_refused(bad, match) -> None:
    from diffdrive_zoo.train_ppo import vec_env_wrappers

    with pytest.raises(ValueError, match=match):
        vec_env_wrappers(bad)
