"""``DiffDriveVecEnv``: the batched env behind stable-baselines3's ``VecEnv`` interface.

The reference is SB3's own ``DummyVecEnv`` over ``gym.make`` envs: for the same seed
the adapter must return the same observations, rewards, dones, ``terminal_observation``
and ``TimeLimit.truncated`` (episodes restart in the same step). Then: seeding, options,
attribute access (a curriculum widening the motor mismatch), ``VecMonitor`` and
``VecNormalize`` on top, and PPO learning a couple of thousand steps.
"""

from __future__ import annotations

import functools

import gymnasium as gym
import numpy as np
import pytest
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import DummyVecEnv, VecMonitor, VecNormalize

from diffdrive_gym.integrations.sb3 import DiffDriveVecEnv
from diffdrive_gym.tasks import DiffDriveLineEnv

ENV_ID = "DiffDriveLine-v0"
SHORT = dict(max_cross_track=0.4, start_offset=0.3, max_heading_error=0.8, start_heading=0.3)
MAX_STEPS = 20
N_ENVS = 6
STRAIGHT = {"motor_constants": (1.0, 1.0), "initial_pose": (0.0, 0.0, 0.0)}


def random_actions(n_steps: int, n_envs: int, seed: int = 0) -> np.ndarray:
    """(n_steps, n_envs, 2) float32: forward with noise on odd envs, pure noise on even."""
    rng = np.random.default_rng(seed)
    noise = rng.uniform(-1.0, 1.0, (n_steps, n_envs, 2))
    forward = np.clip(0.5 + 0.6 * noise, -1.0, 1.0)
    return np.where((np.arange(n_envs) % 2 == 0)[None, :, None], noise, forward).astype(
        np.float32)


def adapter(n_envs: int = N_ENVS, **kwargs) -> DiffDriveVecEnv:
    return DiffDriveVecEnv(n_envs, **{**SHORT, "max_episode_steps": MAX_STEPS, **kwargs})


def dummy(n_envs: int = N_ENVS) -> DummyVecEnv:
    make = functools.partial(gym.make, ENV_ID, max_episode_steps=MAX_STEPS, **SHORT)
    return DummyVecEnv([make] * n_envs)


# ------------------------------------------------------------ against DummyVecEnv


def test_adapter_equals_dummy_vec_env_over_gym_make_envs() -> None:
    actions = random_actions(150, N_ENVS)
    ours, reference = adapter(), dummy()
    assert ours.observation_space == reference.observation_space
    assert ours.action_space == reference.action_space
    for venv in (ours, reference):
        venv.seed(5)
    np.testing.assert_array_equal(ours.reset(), reference.reset())
    n_terminated = n_truncated = 0
    for t, step_actions in enumerate(actions):
        obs, reward, done, infos = ours.step(step_actions)
        ref_obs, ref_reward, ref_done, ref_infos = reference.step(step_actions)
        np.testing.assert_array_equal(obs, ref_obs, err_msg=f"step {t}")
        assert reward.dtype == np.float32
        np.testing.assert_array_equal(reward, ref_reward, err_msg=f"step {t}")
        np.testing.assert_array_equal(done, ref_done, err_msg=f"step {t}")
        assert len(infos) == N_ENVS
        for j in np.flatnonzero(done):
            np.testing.assert_array_equal(infos[j]["terminal_observation"],
                                          ref_infos[j]["terminal_observation"])
            assert infos[j]["TimeLimit.truncated"] == ref_infos[j]["TimeLimit.truncated"]
            n_truncated += infos[j]["TimeLimit.truncated"]
            n_terminated += not infos[j]["TimeLimit.truncated"]
        for j in np.flatnonzero(~done):
            assert "terminal_observation" not in infos[j]
            assert not infos[j].get("TimeLimit.truncated", False)
    assert n_terminated >= 5 and n_truncated >= 5


def test_episode_end_restarts_in_the_same_step() -> None:
    venv = adapter(4)
    venv.set_options(STRAIGHT)  # straight ahead: the episodes end by the time limit
    venv.reset()
    forward = np.full((4, 2), 0.4, np.float32)
    for _ in range(MAX_STEPS - 1):
        assert not np.any(venv.step(forward)[2])
    obs, _, done, infos = venv.step(forward)
    assert np.all(done)
    for j in range(4):
        terminal = infos[j]["terminal_observation"]
        assert terminal.shape == (12,) and terminal.dtype == np.float32
        assert terminal[3] > -1.0  # it was moving ...
        np.testing.assert_array_equal(obs[j, 3:], [-1] + [0] * 8)  # ... the new one is at rest
    obs, reward, done, _ = venv.step(forward)
    assert not np.any(done) and np.all(reward > 0.0)  # no NEXT_STEP dead step in SB3 mode


def test_termination_on_the_time_limit_step_is_not_a_time_limit_truncation() -> None:
    """SB3 bootstraps on TimeLimit.truncated; a real termination on the last allowed step
    must not be marked truncated (DummyVecEnv: truncated and not terminated)."""
    options = {"motor_constants": (1.0, 1.0), "initial_pose": (0.0, 0.2, 0.3)}
    forward = np.array([0.5, 0.5], np.float32)
    probe = DiffDriveLineEnv(**SHORT)
    probe.reset(seed=0, options=options)
    last_step = next(k for k in range(1, 200) if probe.step(forward)[2])
    venv = DiffDriveVecEnv(2, max_episode_steps=last_step, **SHORT)
    venv.set_options(options)
    venv.reset()
    for _ in range(last_step):
        _, _, done, infos = venv.step(np.tile(forward, (2, 1)))
    assert np.all(done)
    assert [info["TimeLimit.truncated"] for info in infos] == [False, False]


# ------------------------------------------------------------------ seed, options


def rollout(venv: DiffDriveVecEnv, seed: int | None, n_steps: int = 60) -> np.ndarray:
    if seed is not None:
        venv.seed(seed)
    observations = [venv.reset()]
    for step_actions in random_actions(n_steps, venv.num_envs, seed=1):
        observations.append(venv.step(step_actions)[0])
    return np.stack(observations)


def test_seed_makes_runs_reproducible() -> None:
    venv = adapter()
    assert venv.seed(3) == [3 + i for i in range(N_ENVS)]
    first = rollout(venv, 3)
    np.testing.assert_array_equal(rollout(venv, 3), first)
    np.testing.assert_array_equal(rollout(adapter(), 3), first)
    assert not np.array_equal(rollout(venv, 4)[0], first[0])
    # without a new seed, reset continues the generators: a different start
    assert not np.array_equal(rollout(venv, None)[0], first[0])


def test_reset_options_apply_to_every_env() -> None:
    venv = adapter(3)
    venv.set_options(STRAIGHT)
    obs = venv.reset()
    np.testing.assert_array_equal(venv.venv.batch.params[:, 9:11], np.ones((3, 2)))
    np.testing.assert_array_equal(obs[:, 0], 0.0)
    venv.reset()  # options are used for one reset only
    assert not np.any(venv.venv.batch.params[:, 9:11] == 1.0)


def test_per_env_options_are_honoured_or_rejected() -> None:
    """SB3's set_options takes a list with one dict per env; applying env 0's dict to
    every env would silently ignore the others."""
    venv = adapter(2)
    venv.set_options([{"motor_constants": (1.0, 1.0)}, {"motor_constants": (0.9, 0.9)}])
    try:
        venv.reset()
    except ValueError:
        return
    np.testing.assert_array_equal(venv.venv.batch.params[:, 9:11], [[1.0, 1.0], [0.9, 0.9]])


# ------------------------------------------------------------ attributes, methods


def test_get_attr_set_attr_env_method() -> None:
    venv = adapter(32, max_episode_steps=5)
    assert venv.get_attr("motor_constant_range") == [(0.95, 1.05)] * 32
    assert venv.get_attr("num_envs", indices=[0, 3]) == [32, 32]
    venv.seed(0)
    venv.reset()
    venv.set_attr("motor_constant_range", (0.9, 1.1))
    assert venv.get_attr("motor_constant_range", indices=0) == [(0.9, 1.1)]
    for _ in range(5):  # every episode ends at step 5 and restarts with the new range
        _, _, done, _ = venv.step(np.zeros((32, 2), np.float32))
    assert np.all(done)
    constants = venv.venv.batch.params[:, 9:11]
    assert np.all((constants >= 0.9) & (constants <= 1.1))
    assert np.any((constants < 0.95) | (constants > 1.05))
    assert venv.env_method("set_task", v_ref=1.5) == [None] * 32
    assert venv.get_attr("task")[0].v_ref == 1.5
    assert venv.env_is_wrapped(gym.Wrapper) == [False] * 32
    with pytest.raises(ValueError, match="motor_constant_range"):
        venv.set_attr("motor_constant_range", (1.2, 1.1))
    assert venv.get_attr("motor_constant_range")[0] == (0.9, 1.1)
    venv.set_attr("motor_constant_range", (1.0, 1.0), indices=[1, 2])  # per env
    assert venv.get_attr("motor_constant_range", indices=[0, 1, 2, 3]) == [
        (0.9, 1.1), (1.0, 1.0), (1.0, 1.0), (0.9, 1.1)]


# ------------------------------------------------------- VecMonitor, VecNormalize


def test_vec_monitor_reports_episodes() -> None:
    venv = VecMonitor(adapter())
    venv.seed(2)
    venv.reset()
    lengths = np.zeros(N_ENVS, dtype=int)
    returns = np.zeros(N_ENVS)
    n_episodes = 0
    for step_actions in random_actions(80, N_ENVS, seed=2):
        _, reward, done, infos = venv.step(step_actions)
        lengths += 1
        returns += reward
        for j in np.flatnonzero(done):
            episode = infos[j]["episode"]
            assert episode["l"] == lengths[j] <= MAX_STEPS
            assert episode["r"] == pytest.approx(returns[j], rel=1e-5)
            lengths[j], returns[j] = 0, 0.0
            n_episodes += 1
    assert n_episodes >= 10


def test_vec_normalize_on_top() -> None:
    raw = adapter()
    venv = VecNormalize(VecMonitor(raw), clip_obs=5.0)
    venv.seed(1)
    venv.reset()
    n_terminal = 0
    for step_actions in random_actions(60, N_ENVS, seed=3):
        obs, reward, done, infos = venv.step(step_actions)
        assert np.all(np.isfinite(obs)) and np.all(np.abs(obs) <= 5.0)
        assert np.all(np.isfinite(reward))
        np.testing.assert_array_equal(venv.get_original_obs(), raw.venv.batch.obs)
        for j in np.flatnonzero(done):
            assert np.all(np.abs(infos[j]["terminal_observation"]) <= 5.0)
            n_terminal += 1
    assert n_terminal >= 5
    assert venv.obs_rms.count > 300


# --------------------------------------------------------------------------- PPO


def test_ppo_learns_on_the_adapter() -> None:
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        venv = VecNormalize(VecMonitor(DiffDriveVecEnv(8, max_episode_steps=100)))
        model = PPO("MlpPolicy", venv, n_steps=128, batch_size=256, n_epochs=2, seed=0,
                    device="cpu", verbose=0)
        before = [p.detach().clone() for p in model.policy.parameters()]
        model.learn(total_timesteps=2048)
    finally:
        torch.set_num_threads(threads)
    assert model.num_timesteps >= 2048
    assert len(model.ep_info_buffer) >= 8  # episodes of 100 steps ended and were logged
    changed = [not torch.equal(a, b) for a, b in zip(before, model.policy.parameters(),
                                                     strict=True)]
    assert all(changed)
    action, _ = model.predict(venv.reset(), deterministic=True)
    assert action.shape == (8, 2) and np.all(np.isfinite(action))
