"""A policy that corrects the LQR (``agents.residual``): the SB3 wrapper it trains in
against the LQR agent in the single env, the composition of the action, the metadata,
and the agent that runs a trained residual policy against SB3 on the wrapped env.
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

from agents import make_agent
from agents.ppo import PPOAgent, metadata_path, read_residual, training_metadata
from agents.residual import MAX_SCALE, check_residual, compose
from agents.residual_wrapper import LQRResidual
from diffdrive_gym.integrations.sb3 import CommandHistory, DiffDriveVecEnv
from diffdrive_gym.tasks import OBSERVATION_NAMES

REPO = Path(__file__).resolve().parents[1]
ENV_ID = "DiffDriveLineRandomized-v1"  # noise, latency and robot spread: all of it matters
N_OBS = len(OBSERVATION_NAMES)
SHORT = dict(max_episode_steps=25)


def lqr_episode(seed: int, n_steps: int, residuals: np.ndarray, scale: float
                ) -> tuple[np.ndarray, np.ndarray, list[np.ndarray]]:
    """The single env driven by LQRAgent plus ``scale`` x residuals (n_steps, 2), over
    episode restarts: observations (n_steps + 1, n_obs) as the vector env reports them
    (the next episode's first after an end), the LQR's commands (n_steps + 1, 2), and
    the terminal observations followed by the LQR's command for them."""
    env = gym.make(ENV_ID, **SHORT)
    lqr = make_agent("lqr", env=env)
    obs, _ = env.reset(seed=seed)
    lqr.reset()
    observations, bases, terminals = [obs], [lqr.act(obs)], []
    for k in range(n_steps):
        action = compose(bases[-1], residuals[k], scale)
        obs, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            terminals.append(np.concatenate([obs, lqr.act(obs)]))
            obs, _ = env.reset()
            lqr.reset()
        observations.append(obs)
        bases.append(lqr.act(obs))
    return np.array(observations), np.array(bases), terminals


def test_wrapper_is_the_lqr_plus_the_scaled_residual_row_by_row() -> None:
    """Each row of the wrapped vector env equals the single env driven by its own LQR
    plus scale x the residual, bitwise, across autoresets (the LQR starts afresh); its
    observation is the env's followed by the LQR's command, terminal ones included."""
    n_envs, n_steps, scale = 3, 60, 0.5
    residuals = np.random.default_rng(3).uniform(-1.5, 1.5, (n_steps, n_envs, 2)).astype(
        np.float32)  # beyond [-1, 1] too: the wrapper clips them
    wrapped = LQRResidual(DiffDriveVecEnv(n_envs, env_id=ENV_ID, **SHORT), scale=scale)
    assert wrapped.observation_space.shape == (N_OBS + 2,)
    wrapped.seed(5)
    rows = [wrapped.reset()]
    terminals: list[list[np.ndarray]] = [[] for _ in range(n_envs)]
    for k in range(n_steps):
        obs, _, dones, infos = wrapped.step(residuals[k])
        rows.append(obs)
        for j in np.flatnonzero(dones):
            terminals[j].append(infos[j]["terminal_observation"])
    rows = np.array(rows)
    for j in range(n_envs):
        observations, bases, ends = lqr_episode(5 + j, n_steps, residuals[:, j], scale)
        np.testing.assert_array_equal(rows[:, j, :N_OBS], observations)
        np.testing.assert_array_equal(rows[:, j, N_OBS:], bases)
        assert len(ends) == len(terminals[j]) >= 2  # the short episodes restarted
        for mine, theirs in zip(terminals[j], ends, strict=True):
            np.testing.assert_array_equal(mine, theirs)


def test_zero_residual_drives_exactly_as_the_lqr() -> None:
    env = gym.make(ENV_ID)
    lqr = make_agent("lqr", env=env)
    wrapped = LQRResidual(DiffDriveVecEnv(1, env_id=ENV_ID), scale=2.0)
    wrapped.seed(9)
    obs_w = wrapped.reset()
    obs, _ = env.reset(seed=9)
    lqr.reset()
    for _ in range(100):
        action = lqr.act(obs)
        np.testing.assert_array_equal(obs_w[0, N_OBS:], action)
        obs, *_ = env.step(action)
        obs_w, *_ = wrapped.step(np.zeros((1, 2), np.float32))
        np.testing.assert_array_equal(obs_w[0, :N_OBS], obs)


def test_env_method_reset_restarts_those_envs_lqrs() -> None:
    wrapped = LQRResidual(DiffDriveVecEnv(2, env_id=ENV_ID), scale=0.5)
    wrapped.seed(0)
    wrapped.reset()
    for _ in range(30):
        obs, *_ = wrapped.step(np.full((2, 2), 0.3, np.float32))
    (first,) = wrapped.env_method("reset", indices=[1])
    lqr = make_agent("lqr", env=gym.make(ENV_ID))  # fresh: nothing wound up before
    lqr.reset()
    np.testing.assert_array_equal(wrapped._base_actions[1], lqr.act(first))
    obs, *_ = wrapped.step(np.zeros((2, 2), np.float32))
    np.testing.assert_array_equal(obs[1, N_OBS:], lqr.act(obs[1, :N_OBS]))


def test_compose_clips_the_residual_and_the_sum() -> None:
    base = np.array([[0.9, -0.2]], np.float32)
    np.testing.assert_array_equal(compose(base, [[3.0, -0.4]], 0.5),
                                  np.array([[1.0, -0.4]], np.float32))
    np.testing.assert_array_equal(compose(base, [[-3.0, 0.0]], 2.0),
                                  np.array([[-1.0, -0.2]], np.float32))


@pytest.mark.parametrize("bad", [0, -0.5, MAX_SCALE + 0.1, float("nan"), "0.5", True])
def test_bad_scales_are_refused(bad) -> None:
    with pytest.raises(ValueError, match="scale"):
        LQRResidual(DiffDriveVecEnv(1, env_id=ENV_ID), scale=bad)


@pytest.mark.parametrize("bad", [{"base": "pid", "scale": 0.5}, {"scale": 0.5},
                                 {"base": "lqr", "scale": 0.0}, "lqr", 0.5])
def test_bad_residual_metadata_is_refused(bad) -> None:
    with pytest.raises(ValueError, match="residual"):
        check_residual("residual", bad)


def test_wrapper_works_on_dummy_vec_env_under_history_and_vec_normalize() -> None:
    """RL Zoo's stack: DummyVecEnv of gym.make envs, both wrappers, VecNormalize; PPO
    runs, and the metadata records the residual."""
    torch.set_num_threads(1)
    venv = VecNormalize(CommandHistory(LQRResidual(VecMonitor(DummyVecEnv(
        [lambda: gym.make(ENV_ID, **SHORT)] * 2)), scale=0.5), 2))
    model = PPO("MlpPolicy", venv, n_steps=32, batch_size=32, n_epochs=1, seed=0,
                device="cpu")
    model.learn(128)
    assert model.observation_space.shape == (N_OBS + 2 + 4,)
    assert training_metadata(venv, ENV_ID)["residual"] == {"base": "lqr", "scale": 0.5}
    assert training_metadata(VecNormalize(DiffDriveVecEnv(1, env_id=ENV_ID)),
                             ENV_ID)["residual"] is None


# ------------------------------------------------------------- training and the agent


@pytest.fixture(scope="module")
def residual_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """train_ppo.train on a YAML entry with both wrappers, a tiny budget."""
    return train_tiny(tmp_path_factory.mktemp("residual"), ENV_ID,
                      "  policy_kwargs: \"dict(log_std_init=0.0)\"\n"
                      "  vec_env_wrapper:\n    - agents.residual_wrapper.LQRResidual:\n"
                      "        scale: 0.5\n    - diffdrive_gym.integrations.sb3.CommandHistory:\n"
                      "        length: 2\n")


@pytest.mark.filterwarnings("error::RuntimeWarning")  # the checkpoints must pickle the env
def test_training_records_the_residual_and_the_agent_runs_the_lqr(residual_run: Path) -> None:
    """The metadata names the LQR and the scale; PPOAgent on the plain env acts as SB3
    does on the wrapped, normalised env, step by step over two seeded episodes: the LQR
    exactly, the network (compiled, agents.network) to float32 rounding; both envs are
    driven by the agent's network output, so they stay the same."""
    model_path = residual_run / "model.zip"
    recorded = json.loads(metadata_path(model_path).read_text())
    assert recorded["residual"] == {"base": "lqr", "scale": 0.5}
    assert read_residual(model_path) == {"base": "lqr", "scale": 0.5}
    env = gym.make(ENV_ID)
    agent = PPOAgent(env, model_path=model_path)
    assert agent.residual == {"base": "lqr", "scale": 0.5} and agent.command_history == 2
    model = PPO.load(model_path, device="cpu")
    reference = VecNormalize.load(str(residual_run / "vecnormalize.pkl"), CommandHistory(
        LQRResidual(DiffDriveVecEnv(1, env_id=ENV_ID), scale=0.5), 2))
    reference.training = False
    changed = 0
    for episode in range(2):  # the second one checks that reset forgets the first
        obs, _ = env.reset(seed=21 + episode)
        reference.seed(21 + episode)
        reference_obs = reference.reset()
        agent.reset()
        for _ in range(40):
            residual, _ = model.predict(reference_obs, deterministic=True)
            base = reference.venv.venv._base_actions[0].copy()
            action = agent.act(obs)
            np.testing.assert_array_equal(agent.last_input[None], reference.get_original_obs())
            network = agent.network(agent.last_input[None])
            assert np.abs(network - np.clip(residual, -1, 1)).max() <= 1e-6
            np.testing.assert_array_equal(action, compose(base, network[0], 0.5))
            changed += int(np.any(action != base))
            obs, *_ = env.step(action)
            reference_obs, *_ = reference.step(network)
    assert changed > 0  # the network's output reached the robot


def test_agent_refuses_a_residual_model_on_another_observation(residual_run: Path) -> None:
    with pytest.raises(ValueError, match="LQR"):
        PPOAgent(gym.make("DiffDrivePath-v1"), model_path=residual_run / "model.zip")


def test_agent_without_the_metadata_says_what_is_missing(residual_run: Path,
                                                         tmp_path: Path) -> None:
    """An RL Zoo model (no model.json beside it) takes more than the observation: the
    error names the missing file instead of guessing."""
    import shutil

    shutil.copy(residual_run / "model.zip", tmp_path / "zoo.zip")
    shutil.copy(residual_run / "vecnormalize.pkl", tmp_path / "vecnormalize.pkl")
    with pytest.raises(ValueError, match="zoo.json saying what else it takes"):
        PPOAgent(gym.make(ENV_ID), model_path=tmp_path / "zoo.zip")
