"""The parking task's shipped learned policy and its evaluation: ``make_agent("ppo")`` on
the flat parking id loads the shipped residual policy (PPO on move_to_pose), which parks
from seeded goals; ``evaluate.py --task parking`` runs the real agents on a tiny seeded
set and writes its table, JSON and plots."""

from __future__ import annotations

import json
import math

import gymnasium as gym
import numpy as np
import pytest

import diffdrive_gym  # noqa: F401 (registers the ids)
from agents import make_agent
from agents.move_to_pose import MoveToPoseAgent
from agents.ppo import PPOAgent, shipped_policy_files
from diffdrive_zoo import evaluate
from diffdrive_zoo.parking_evaluation import (
    parking_evaluation_set,
    run_parking_episode,
    summarise,
)

FLAT_ID = "DiffDriveParkingFlat-v0"


def test_make_agent_ppo_on_the_parking_env_is_the_shipped_residual_policy() -> None:
    env = gym.make(FLAT_ID)
    agent = make_agent("ppo", env=env)
    assert isinstance(agent, PPOAgent)
    assert agent.residual["base"] == "move_to_pose" and isinstance(agent.base, MoveToPoseAgent)
    model, stats = shipped_policy_files(FLAT_ID)
    assert model.is_file() and stats.is_file()
    trained = json.loads(model.with_suffix(".json").read_text())
    assert trained["env_id"] == FLAT_ID and trained["task"] == "FlatParkingTask"


def test_the_shipped_policy_parks_from_seeded_goals() -> None:
    env = gym.make(FLAT_ID)
    agent = make_agent("ppo", env=env)
    runs = [run_parking_episode(env, agent, options)
            for options in parking_evaluation_set(env, 4, seed=7)]
    summary = summarise(runs)
    assert summary["success_rate"] == 1.0, [run.metrics() for run in runs]
    for run in runs:  # the task's own test held at the end
        assert run.distance_to_goal[-1] <= env.unwrapped.task.position_tolerance
        assert abs(run.heading_error[-1]) <= env.unwrapped.task.heading_tolerance


def test_the_parking_policy_is_refused_on_a_tracking_task() -> None:
    model, _ = shipped_policy_files(FLAT_ID)
    with pytest.raises(ValueError, match="trained on"):
        make_agent("ppo", env=gym.make("DiffDriveLine-v0"), model_path=model)


def test_the_evaluation_set_is_seeded_and_within_the_tasks_ranges() -> None:
    env = gym.make(FLAT_ID)
    task = env.unwrapped.task
    first, again = parking_evaluation_set(env, 6), parking_evaluation_set(env, 6)
    assert first == again and first != parking_evaluation_set(env, 6, seed=1)
    for options in first:
        distance = math.hypot(*options["goal"][:2])
        assert task.goal_distance_range[0] <= distance <= task.goal_distance_range[1]
        low, high = task.motor_constant_range
        assert all(low <= k <= high for k in options["motor_constants"])


def test_evaluate_task_parking_writes_its_table_and_plots(tmp_path, capsys) -> None:
    assert evaluate.main(["--task", "parking", "--episodes", "2", "--out", str(tmp_path)]) == 0
    summary = json.loads((tmp_path / "results_parking.json").read_text())
    assert list(summary) == ["move_to_pose", "ppo"]
    for table in summary.values():
        assert table["episodes"] == 2 and table["success_rate"] == 1.0
        assert 0 < table["median_time_to_park_s"] < 20
        assert table["median_final_position_error_m"] < 0.05
        assert table["median_path_length_m"] > 0.5
    assert summary["move_to_pose"]["time_to_park_ratio"] == 1.0
    table = (tmp_path / "results_parking.md").read_text()
    assert "| move_to_pose | 100 % |" in table and "| ppo | 100 % |" in table
    for name in ("parking_paths.png", "parking_errors.png"):
        data = (tmp_path / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000
    assert "results" not in capsys.readouterr().err


def test_evaluate_task_parking_refuses_tracking_only_options(capsys) -> None:
    with pytest.raises(SystemExit):
        evaluate.parse_args(["--task", "parking", "--html"])
    assert "--task parking" in capsys.readouterr().err


def test_metrics_of_an_episode_that_did_not_park() -> None:
    env = gym.make(FLAT_ID)
    options = parking_evaluation_set(env, 1)[0]

    class Still:
        def reset(self) -> None:
            pass

        def act(self, obs: np.ndarray) -> np.ndarray:
            return np.zeros(2, dtype=np.float32)

    run = run_parking_episode(env, Still(), options)
    metrics = run.metrics()
    assert metrics["success"] == 0.0 and math.isnan(metrics["time_to_park_s"])
    assert metrics["path_length_m"] < 1e-6 and metrics["roughness"] == 0.0
    assert math.isclose(metrics["final_position_error_m"], math.hypot(*options["goal"][:2]),
                        rel_tol=1e-6)
    assert math.isnan(summarise([run])["median_time_to_park_s"])


def test_a_parking_residual_run_resumed_is_bitwise_the_uninterrupted_one(tmp_path) -> None:
    """train_ppo.py on the shipped parking entry (the residual on move_to_pose, whose
    per-env controllers are pickled with the training env in each checkpoint): a run
    stopped at 2048 steps and resumed to 4096 equals one run of 4096, bitwise
    (``diffdrive-zoo compare``). A constant learning rate: the entry's linear decay
    depends on the budget, which the first part's differs from."""
    import os
    import subprocess
    import sys
    from pathlib import Path

    import yaml

    from diffdrive_zoo.train_ppo import DEFAULT_CONFIG, read_entry

    repo = Path(__file__).resolve().parents[1]
    env = {**os.environ, "MPLBACKEND": "Agg", "OMP_NUM_THREADS": "1"}

    def run(*args: str) -> str:
        done = subprocess.run([sys.executable, *args], cwd=repo, capture_output=True,
                              text=True, timeout=300, env=env)
        assert done.returncode == 0, done.stderr[-3000:]
        return done.stdout

    entry = {**read_entry(DEFAULT_CONFIG, FLAT_ID), "learning_rate": 3e-4}
    config = tmp_path / "ppo.yml"
    config.write_text(yaml.safe_dump({FLAT_ID: entry}))
    common = ["--env-id", FLAT_ID, "--config", str(config), "--n-envs", "4", "--seed", "5",
              "--eval-every", "2048", "--eval-episodes", "2", "--checkpoint-every", "1024",
              "--no-progress-bar"]
    whole, parts = tmp_path / "whole", tmp_path / "parts"
    run("scripts/train_ppo.py", *common, "--timesteps", "4096", "--out", str(whole))
    run("scripts/train_ppo.py", *common, "--timesteps", "2048", "--out", str(parts))
    resumed = run("scripts/train_ppo.py", "--resume", str(parts), "--timesteps", "4096",
                  "--no-progress-bar")
    assert "resuming" in resumed and "holds no env state" not in resumed
    trained = json.loads((parts / "model.json").read_text())
    assert trained["residual"] == {"base": "move_to_pose", "scale": 0.3}
    compared = run("-m", "diffdrive_zoo", "compare", str(parts / "model.zip"), "--against",
                   str(whole / "model.zip"))
    assert "network weights: bitwise equal" in compared
    assert "normalisation statistics: bitwise equal" in compared
