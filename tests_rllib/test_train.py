"""RLlib PPO on the native vector env: checkpoint, restore, agent, env_config, routes."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import diffdrive_gym
from agents import make_agent
from diffdrive_gym.integrations import rllib as drl
from diffdrive_zoo import train_rllib

SMALL = {**drl.load_hyperparams(), "rollout_fragment_length": 32, "minibatch_size": 256,
         "num_epochs": 2}
"""The YAML's PPO with 32-step fragments: 16 envs x 32 = 512 env steps per iteration."""


def short_run(out: Path, *extra: str) -> dict:
    """``train_rllib.py`` in-process: one runner, 16 native envs, about 2 iterations."""
    hyperparams = out.parent / f"{out.name}_hp.yml"
    hyperparams.write_text(json.dumps({diffdrive_gym.ENV_ID: SMALL}))  # JSON is YAML
    args = train_rllib.parse_args(["--num-env-runners", "1", "--envs-per-runner", "16",
                                   "--timesteps", "1000", "--hyperparams", str(hyperparams),
                                   "--out", str(out), *extra])
    return train_rllib.train(args)


def test_training_writes_checkpoint_restores_and_runs_as_agent(ray_local: None,
                                                               tmp_path: Path) -> None:
    first = short_run(tmp_path / "first")
    checkpoint = Path(first["checkpoint"])
    assert (checkpoint / "rllib_checkpoint.json").is_file()
    summary = json.loads((tmp_path / "first" / "summary.json").read_text())
    assert summary["steps"] >= 1000 and summary["iterations"] >= 2
    assert summary["steps_per_s"] > 0 and summary["wall_s"] > 0
    assert len((tmp_path / "first" / "progress.jsonl").read_text().splitlines()) >= 2

    second = short_run(tmp_path / "second", "--restore", str(checkpoint))
    assert second["restored_from"] == str(checkpoint)
    assert second["steps"] >= 1000
    assert second["lifetime_steps"] >= first["steps"] + second["steps"]
    assert second["last"]["iteration"] > first["last"]["iteration"]  # continued, not anew

    env = gym.make(diffdrive_gym.ENV_ID)
    agent = make_agent("rllib", checkpoint=second["checkpoint"])
    obs, _ = env.reset(seed=3)
    agent.reset()
    steps, done = 0, False
    while not done:
        action = agent.act(obs)
        assert action.dtype == np.float32 and action.shape == (2,)
        assert np.all(np.abs(action) <= 1.0)
        assert np.array_equal(action, agent.act(obs))  # deterministic
        obs, _, terminated, truncated, _ = env.step(action)
        steps, done = steps + 1, terminated or truncated
    assert truncated or terminated
    assert 1 <= steps <= env.spec.max_episode_steps
    env.close()


def one_iteration(config: Any) -> dict:
    algo = config.build_algo()
    try:
        return algo.train()
    finally:
        algo.stop()


@pytest.mark.parametrize("route", ["module", "register_env"])
def test_env_reaches_workers_by_route(ray_local: None, route: str) -> None:
    """Without the callbacks nothing else imports diffdrive_gym in the workers. (The
    third route, the bare id with ``worker_process_setup_hook``, needs a ``ray.init``
    of its own: test_multinode's run uses it.)"""
    config = drl.ppo_config(num_env_runners=1, envs_per_runner=16, hyperparams=SMALL,
                            route=route, episode_stats=False)
    expected = {"module": "diffdrive_gym:DiffDriveLine-v0",
                "register_env": "diffdrive/DiffDriveLine-v0"}[route]
    assert config.env == expected
    result = one_iteration(config)
    assert result["env_runners"]["num_env_steps_sampled_lifetime"] >= 512


def test_bare_id_fails_in_the_workers_without_a_route(ray_local: None) -> None:
    """Why the routes exist: the workers never imported diffdrive_gym. (RLlib 2.61's
    driver reports the runner's NameNotFound as an IndexError from build_algo.)"""
    config = drl.ppo_config(num_env_runners=1, envs_per_runner=4, hyperparams=SMALL,
                            route="setup_hook", episode_stats=False)  # no hook in ray_local
    assert config.env == "DiffDriveLine-v0"
    with pytest.raises(Exception):  # noqa: B017 - RLlib's wrapping varies by version
        config.build_algo()


def test_env_config_reaches_the_constructor(ray_local: None) -> None:
    config = drl.ppo_config(env_config={"motor_constant_range": (0.8, 0.85)},
                            num_env_runners=1, envs_per_runner=16, hyperparams=SMALL)
    assert config.env_config == {"motor_constant_range": (0.8, 0.85)}
    runners = one_iteration(config)["env_runners"]
    assert 0.8 <= runners["motor_constant_min"] <= runners["motor_constant_max"] <= 0.85

    default = one_iteration(drl.ppo_config(num_env_runners=1, envs_per_runner=16,
                                           hyperparams=SMALL))["env_runners"]
    assert default["motor_constant_min"] >= 0.95 and default["motor_constant_max"] <= 1.05


def test_unknown_env_config_key_is_a_clear_error_before_training(
        monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    with pytest.raises(ValueError, match=r"unknown key\(s\) \['bogus'\].*motor_constant_range"):
        drl.ppo_config(env_config={"bogus": 1, "v_ref": 2.0})

    import ray

    def no_ray(*args: Any, **kwargs: Any) -> None:
        raise AssertionError("Ray must not start for a bad env_config")

    monkeypatch.setattr(ray, "init", no_ray)
    code = train_rllib.main(["--env-config", '{"motor_constant_rnage": [0.9, 1.1]}',
                             "--out", str(tmp_path / "never")])
    assert code == 2
    assert not (tmp_path / "never").exists()


def test_bad_env_config_value_fails_in_the_driver() -> None:
    with pytest.raises(ValueError, match="motor_constant_range"):
        drl.check_env_config(diffdrive_gym.ENV_ID, {"motor_constant_range": (1.2, 0.8)})


def test_allowed_keys_come_from_the_vector_entry_point() -> None:
    keys = drl.env_constructor_keys("diffdrive_gym:DiffDriveLine-v0")
    assert "motor_constant_range" in keys and "v_ref" in keys
    assert "num_envs" not in keys and "render_mode" not in keys
    with pytest.raises(ValueError, match="unknown env id"):
        drl.env_constructor_keys("NoSuchEnv-v0")
