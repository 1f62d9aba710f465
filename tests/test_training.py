"""The PPO pipeline: train_ppo.py, evaluate.py and the shipped policy.

The training and evaluation scripts run as a user runs them (subprocesses, tiny
budgets); the shipped policy is checked to load from an installed copy of the package
and to meet the task's targets on the post's case.
"""

from __future__ import annotations

import json
import os
import pickle
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import diffdrive_gym
from agents import make_agent
from agents.ppo import PPOAgent, shipped_policy_files
from diffdrive_gym.tasks import OBSERVATION_NAMES

REPO = Path(__file__).resolve().parents[1]
POST_CASE = {"motor_constants": (1.0, 0.99), "initial_pose": (0.0, 0.0, 0.0)}


def run_script(*args: str, cwd: Path = REPO, timeout: float = 300) -> str:
    done = subprocess.run([sys.executable, *args], cwd=cwd, capture_output=True, text=True,
                          timeout=timeout, env={**os.environ, "MPLBACKEND": "Agg"})
    assert done.returncode == 0, done.stderr[-3000:]
    return done.stdout


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """train_ppo.py with a 4096-step budget (two PPO updates of 8 envs x 256 steps)."""
    out = tmp_path_factory.mktemp("ppo")
    run_script("scripts/train_ppo.py", "--timesteps", "4096", "--n-envs", "8", "--seed", "3",
               "--out", str(out), "--eval-every", "2048", "--eval-episodes", "2",
               "--checkpoint-every", "2048", "--no-progress-bar")
    return out


def test_training_writes_a_loadable_model_and_statistics(tiny_run: Path) -> None:
    for name in ("model.zip", "vecnormalize.pkl", "train_summary.json", "evaluations.npz",
                 "best/best_model.zip"):
        assert (tiny_run / name).is_file(), name
    assert list((tiny_run / "checkpoints").glob("ppo_*_steps.zip"))
    assert list((tiny_run / "tb").iterdir()), "no TensorBoard log"
    assert not list(tiny_run.rglob("*.tmp")), "a temporary file was left behind"
    summary = json.loads((tiny_run / "train_summary.json").read_text())
    assert summary["timesteps"] >= 4096 and summary["n_envs"] == 8 and summary["seed"] == 3
    assert summary["steps_per_s"] > 0
    trained_on = json.loads((tiny_run / "model.json").read_text())
    assert trained_on["env_id"] == diffdrive_gym.ENV_ID
    assert trained_on["observation_names"] == list(OBSERVATION_NAMES)
    agent = PPOAgent(model_path=tiny_run / "model.zip")  # statistics found beside it
    env = gym.make(diffdrive_gym.ENV_ID)
    obs, _ = env.reset(seed=0)
    action = agent.act(obs)
    assert action.shape == (2,) and action.dtype == np.float32
    assert np.all(np.abs(action) <= 1.0)


def test_evaluate_runs_on_the_trained_model(tiny_run: Path, tmp_path: Path) -> None:
    stdout = run_script("scripts/evaluate.py", "--ppo-model", str(tiny_run / "model.zip"),
                        "--episodes", "1", "--out", str(tmp_path))
    for name in ("open_loop", "pid", "lqr", "pure_pursuit", "ppo"):
        assert f"| {name} |" in stdout
    results = json.loads((tmp_path / "results.json").read_text())
    assert set(results) == {"open_loop", "pid", "lqr", "pure_pursuit", "ppo"}
    assert all(0.0 <= r["roughness"] < 0.1 for r in results.values())
    assert all(r["episodes"] == 2 for r in results.values())  # the post's case + 1
    assert results["open_loop"]["terminations"] >= 1  # it drifts off, as in the post
    for name in ("paths_post_case.png", "cross_track_error.png", "summary.png", "results.md"):
        assert (tmp_path / name).stat().st_size > 0, name


def test_evaluate_path_task_writes_its_table_and_plots(tmp_path: Path) -> None:
    """--task path with one random path: the named shapes (6 episodes) + 1."""
    stdout = run_script("scripts/evaluate.py", "--task", "path", "--agents", "pid",
                        "pure_pursuit", "--episodes", "1", "--out", str(tmp_path))
    assert "| pid |" in stdout and "| pure_pursuit |" in stdout
    results = json.loads((tmp_path / "results_path.json").read_text())
    assert set(results) == {"pid", "pure_pursuit"}
    for row in results.values():
        assert row["episodes"] == 7 and row["terminations"] == 0
        assert row["circle_ss_rms_cte_m"] <= 0.02
        assert row["min_progress_fraction"] >= 0.9
        assert 0.0 <= row["roughness"] < 0.1
    for name in ("paths_figure_eight.png", "path_cross_track_error.png", "results_path.md"):
        assert (tmp_path / name).stat().st_size > 0, name
    assert not list(tmp_path.glob("*.tmp"))


def test_evaluate_records_a_video_per_agent(tmp_path: Path) -> None:
    run_script("scripts/evaluate.py", "--agents", "open_loop", "--episodes", "1",
               "--no-plots", "--video", "--out", str(tmp_path))
    videos = list((tmp_path / "videos" / "open_loop").glob("*.mp4"))
    assert len(videos) == 1 and videos[0].stat().st_size > 10_000


def test_evaluate_rejects_bad_arguments(tmp_path: Path) -> None:
    done = subprocess.run([sys.executable, "scripts/evaluate.py", "--episodes", "0",
                           "--out", str(tmp_path)], cwd=REPO, capture_output=True, text=True)
    assert done.returncode != 0 and "--episodes" in done.stderr


def test_hyperparameters_are_the_rl_zoo_format() -> None:
    from diffdrive_zoo.train_ppo import DEFAULT_CONFIG, load_hyperparams

    hyperparams = load_hyperparams(DEFAULT_CONFIG)
    assert hyperparams["policy"] == "MlpPolicy"
    assert {"n_envs", "n_timesteps", "policy_kwargs", "normalize"} <= set(hyperparams)
    assert isinstance(hyperparams["policy_kwargs"], dict)
    with pytest.raises(ValueError, match="no entry"):
        load_hyperparams(DEFAULT_CONFIG, env_id="Nope-v0")
    path = load_hyperparams(DEFAULT_CONFIG, env_id="DiffDrivePath-v0")
    assert path["policy"] == "MlpPolicy" and isinstance(path["policy_kwargs"], dict)
    if callable(path["learning_rate"]):  # RL Zoo's lin_<initial>
        assert path["learning_rate"](0.5) == pytest.approx(0.5 * path["learning_rate"](1.0))


def test_linear_schedule_is_rl_zoos_and_rejects_other_strings() -> None:
    from diffdrive_zoo.train_ppo import linear_schedule

    schedule = linear_schedule("lin_1e-3")
    assert schedule(1.0) == pytest.approx(1e-3) and schedule(0.0) == 0.0
    assert schedule(-0.2) == 0.0, "past the budget (SB3's last rollout) it stays at 0"
    for bad in ("1e-3", "lin_x", "exp_1e-3"):
        with pytest.raises(ValueError, match="lin_<number>"):
            linear_schedule(bad)


def test_ppo_agent_matches_sb3_predict_with_vecnormalize() -> None:
    """The agent's own normalisation + policy call equals SB3's VecNormalize + predict."""
    from stable_baselines3 import PPO

    model_path, stats_path = shipped_policy_files()
    agent = PPOAgent()
    model = PPO.load(model_path, device="cpu")
    with open(stats_path, "rb") as handle:
        normalizer = pickle.load(handle)
    env = gym.make(diffdrive_gym.ENV_ID)
    obs, _ = env.reset(seed=5)
    for _ in range(50):
        expected, _ = model.predict(normalizer.normalize_obs(obs[None]), deterministic=True)
        action = agent.act(obs)
        np.testing.assert_allclose(action, np.clip(expected[0], -1, 1), atol=1e-6)
        obs, *_ = env.step(action)


def test_shipped_policy_meets_the_targets_on_the_post_case() -> None:
    """K2 = 0.99 from the line: steady-state RMS <= 1 cm, at v_ref, never terminating."""
    env = gym.make(diffdrive_gym.ENV_ID)
    agent = make_agent("ppo")
    obs, info = env.reset(seed=0, options=POST_CASE)
    agent.reset()
    errors, speeds, x_start = [], [], info["pose"][0]
    for _ in range(400):
        obs, reward, terminated, truncated, info = env.step(agent.act(obs))
        errors.append(info["cross_track_error"])
        speeds.append(info["speed"])
        assert not terminated
    assert truncated
    steady = np.array(errors[200:])
    assert np.sqrt(np.mean(steady**2)) <= 0.01
    assert abs(np.mean(speeds[200:]) - 2.0) <= 0.1
    assert info["pose"][0] - x_start >= 0.9 * 2.0 * 20.0  # no parking


def test_shipped_policy_loads_from_an_installed_package(tmp_path: Path) -> None:
    """pip-install the package (no deps) into a folder and load "ppo" from there."""
    target = tmp_path / "site"
    subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "--no-build-isolation",
                    "--quiet", "--target", str(target), str(REPO)], check=True,
                   capture_output=True, timeout=300)
    code = (
        "import agents, numpy as np; from agents import make_agent;"
        "agent = make_agent('ppo');"
        "print(agents.__file__);"
        "print(agent.act(np.zeros(12, dtype=np.float32)).tolist())"
    )
    env = {**os.environ, "PYTHONPATH": str(target)}
    done = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-3000:]
    location, action = done.stdout.strip().splitlines()[-2:]
    assert Path(location).resolve().is_relative_to(target.resolve())
    assert len(json.loads(action)) == 2


def test_ppo_agent_rejects_missing_files(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="model_path"):
        PPOAgent(model_path=tmp_path / "nothing.zip")
    with pytest.raises(ValueError, match="stats_path"):
        PPOAgent(model_path=shipped_policy_files()[0], stats_path=tmp_path / "nothing.pkl")


def test_ppo_agent_refuses_an_env_it_was_not_trained_on() -> None:
    """The shipped line policy reads its training env from the JSON beside it."""
    make_agent("ppo", env=gym.make(diffdrive_gym.ENV_ID))  # the env it was trained on
    with pytest.raises(ValueError, match="v_ref"):
        make_agent("ppo", env=gym.make(diffdrive_gym.ENV_ID, v_ref=1.5))
    with pytest.raises(ValueError, match="another task"):
        make_agent("ppo", env=gym.make("DiffDrivePath-v0"),
                   model_path=shipped_policy_files()[0])
    with pytest.raises(ValueError, match="come from the env"):
        make_agent("ppo", env=gym.make(diffdrive_gym.ENV_ID), v_ref=2.0)


def shipped_v1_episode(env_kwargs: dict, seed: int) -> tuple[float, float, float]:
    """(steady mean |a_t - a_t-1| per motor, steady RMS cross-track error m, progress m) of
    the shipped DiffDriveLine-v1 policy in one 20 s episode."""
    env = gym.make("DiffDriveLine-v1", motor_constant_range=(0.9, 1.1), **env_kwargs)
    agent = make_agent("ppo", env=env)
    obs, info = env.reset(seed=seed, options=None if seed else {
        "motor_constants": (1.0, 0.99), "initial_pose": (0.0, 0.0, 0.0)})
    errors, actions, done = [], [], False
    while not done:
        action = agent.act(obs)
        obs, _, terminated, truncated, info = env.step(action)
        assert not terminated
        errors.append(info["cross_track_error"])
        actions.append(action)
        done = truncated
    half = len(errors) // 2
    roughness = float(np.mean(np.abs(np.diff(np.array(actions)[half:], axis=0))))
    return roughness, float(np.sqrt(np.mean(np.square(errors[half:])))), float(info["progress"])


def test_shipped_v1_policy_is_smooth_and_tolerates_latency() -> None:
    """Issue targets on three seeded episodes (the post's case and two random starts), so
    a retrained policy that chatters or falls apart under 50 ms of latency cannot land:
    nominal roughness <= 0.01 per step and mean steady RMS <= 0.1 cm; one step of delay:
    mean steady RMS <= 0.5 cm; two steps (100 ms): no limit cycle, steady RMS <= 0.1 cm
    and roughness <= 0.01 (the memoryless policy before the command history wove 1.2 cm
    peak to peak there); 95 % of v_ref x 20 s driven."""
    nominal = np.array([shipped_v1_episode({}, seed) for seed in range(3)])
    delayed = np.array([shipped_v1_episode({"action_delay": 1}, seed) for seed in range(3)])
    delayed_2 = np.array([shipped_v1_episode({"action_delay": 2}, seed) for seed in range(3)])
    assert nominal[:, 0].max() <= 0.01
    assert nominal[:, 1].mean() <= 0.001
    assert delayed[:, 1].mean() <= 0.005
    assert delayed_2[:, 1].max() <= 0.001 and delayed_2[:, 0].max() <= 0.01
    for run in (nominal, delayed, delayed_2):
        assert run[:, 2].min() >= 0.95 * 40.0
