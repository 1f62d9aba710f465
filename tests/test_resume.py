"""Crash-safe training: a SIGKILLed run resumes to its step count, bitwise the run that was
not killed; two runs with one seed are bitwise equal; every checkpoint and best/ load as
agents; the learning rate never goes below the schedule's end.

Each run is ``scripts/train_ppo.py`` in a subprocess, as a user runs it: DiffDriveLine-v0,
8 envs x 256 steps per rollout, 4 rollouts (8192 steps), an evaluation and a checkpoint
every 2048 steps.
"""

from __future__ import annotations

import io
import json
import os
import pickle
import signal
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import torch

import diffdrive_gym
from agents import make_agent
from diffdrive_gym.cache import file_lock
from diffdrive_zoo import checkpoints, train_ppo
from diffdrive_zoo.train_ppo import DEFAULT_CONFIG, LOCK_FILE

REPO = Path(__file__).resolve().parents[1]
STEPS = 8192
RUN = ["scripts/train_ppo.py", "--timesteps", str(STEPS), "--n-envs", "8", "--seed", "3",
       "--eval-every", "2048", "--eval-episodes", "2", "--checkpoint-every", "2048",
       "--keep-checkpoints", "2", "--no-progress-bar"]
TIMEOUT = 300


def environment() -> dict[str, str]:
    return {**os.environ, "MPLBACKEND": "Agg", "OMP_NUM_THREADS": "1"}


def train(*args: str) -> subprocess.CompletedProcess:
    done = subprocess.run([sys.executable, *args], cwd=REPO, capture_output=True, text=True,
                          timeout=TIMEOUT, env=environment())
    assert done.returncode == 0, done.stderr[-3000:]
    return done


def saved_run(out: Path) -> dict[str, object]:
    """The final model's weights, Adam state and statistics, and the evaluations."""
    with zipfile.ZipFile(out / "model.zip") as archive:
        weights = torch.load(io.BytesIO(archive.read("policy.pth")), map_location="cpu")
        optimizer = torch.load(io.BytesIO(archive.read("policy.optimizer.pth")),
                               map_location="cpu")
    with open(out / "vecnormalize.pkl", "rb") as handle:
        stats = pickle.load(handle)
    with np.load(out / "evaluations.npz") as data:
        evaluations = {key: data[key].copy() for key in data.files}
    return {"weights": weights, "optimizer": optimizer, "stats": stats,
            "evaluations": evaluations}


def assert_bitwise_equal(a: dict, b: dict) -> None:
    assert a["weights"].keys() == b["weights"].keys()
    for key in a["weights"]:
        assert torch.equal(a["weights"][key], b["weights"][key]), key
    moments_a, moments_b = a["optimizer"]["state"], b["optimizer"]["state"]
    for key in moments_a:
        for moment in ("exp_avg", "exp_avg_sq"):
            assert torch.equal(moments_a[key][moment], moments_b[key][moment]), (key, moment)
    for name in ("mean", "var", "count"):
        assert np.array_equal(getattr(a["stats"].obs_rms, name),
                              getattr(b["stats"].obs_rms, name)), name
    for key in a["evaluations"]:
        assert np.array_equal(a["evaluations"][key], b["evaluations"][key]), key


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("uninterrupted")
    train(*RUN, "--out", str(out))
    return out


@pytest.fixture(scope="module")
def killed_and_resumed(tmp_path_factory: pytest.TempPathFactory) -> dict[str, object]:
    """The same run SIGKILLed as soon as its first checkpoint is complete, with a
    half-written later checkpoint and a temporary file planted as a kill would leave
    them, then ``--resume``d."""
    out = tmp_path_factory.mktemp("killed")
    process = subprocess.Popen([sys.executable, *RUN, "--out", str(out)], cwd=REPO,
                               env=environment(), stdout=subprocess.DEVNULL,
                               stderr=subprocess.PIPE, text=True)
    first = checkpoints.Checkpoint(out / checkpoints.CHECKPOINT_DIR, 2048)
    deadline = time.monotonic() + TIMEOUT
    while not first.metadata.exists():
        assert process.poll() is None, f"the run ended first:\n{process.stderr.read()[-3000:]}"
        assert time.monotonic() < deadline, "no checkpoint appeared"
        time.sleep(0.02)
    process.send_signal(signal.SIGKILL)
    process.wait(timeout=60)
    process.stderr.close()
    left = {"returncode": process.returncode, "model_zip": (out / "model.zip").exists(),
            "complete": [c.steps for c in checkpoints.checkpoints(first.directory)]}
    # What older savers left when killed: a 0-byte checkpoint without its JSON, a newer
    # one whose zip was cut short, a temporary file.
    half = checkpoints.Checkpoint(first.directory, 3000)
    half.model.write_bytes(b"")
    half.stats.write_bytes(b"")
    broken = checkpoints.Checkpoint(first.directory, 5000)
    for path in broken.files():
        path.write_bytes(first.model.read_bytes()[:100] if path == broken.model else b"{}")
    stray = out / "model.zip.12345.tmp.zip"
    stray.write_bytes(b"PK")
    done = train("scripts/train_ppo.py", "--resume", str(out), "--no-progress-bar")
    return {"out": out, "left": left, "stdout": done.stdout, "planted": [half, broken],
            "stray": stray}


def test_a_killed_run_resumes_to_its_step_count(killed_and_resumed) -> None:
    out, left = killed_and_resumed["out"], killed_and_resumed["left"]
    assert left["returncode"] == -signal.SIGKILL and not left["model_zip"]
    assert left["complete"] and left["complete"][0] == 2048
    assert f"resuming {out} at step {max(left['complete'])}" in killed_and_resumed["stdout"]
    summary = json.loads((out / "train_summary.json").read_text())
    assert summary["timesteps"] == STEPS and summary["resumed_from"] == max(left["complete"])
    assert json.loads((out / "model.json").read_text())["num_timesteps"] == STEPS
    env = gym.make(diffdrive_gym.ENV_ID)
    agent = make_agent("ppo", env=env, model_path=out / "model.zip")
    obs, _ = env.reset(seed=0)
    assert agent.act(obs).shape == (2,)
    assert not killed_and_resumed["stray"].exists(), "the killed writer's temporary stayed"
    for planted in killed_and_resumed["planted"]:
        assert not any(path.exists() for path in planted.files()), planted
    assert not list(out.rglob("*.tmp*"))


def test_a_resumed_run_is_bitwise_the_uninterrupted_one(killed_and_resumed,
                                                        uninterrupted) -> None:
    """Same machine, same versions: weights, Adam moments, VecNormalize statistics and
    the evaluation history all equal (the env's robots, generators and wrappers'
    memories are restored, not restarted)."""
    assert_bitwise_equal(saved_run(killed_and_resumed["out"]), saved_run(uninterrupted))


def test_two_runs_with_one_seed_are_bitwise_equal(uninterrupted, tmp_path: Path) -> None:
    """And ``diffdrive-zoo compare`` says so (main.sh's check of the retrained policy)."""
    train(*RUN, "--out", str(tmp_path))
    assert_bitwise_equal(saved_run(tmp_path), saved_run(uninterrupted))
    done = train("-m", "diffdrive_zoo", "compare", str(tmp_path / "model.zip"), "--against",
                 str(uninterrupted / "model.zip"))
    assert "network weights: bitwise equal" in done.stdout
    assert "normalisation statistics: bitwise equal" in done.stdout
    assert "| this model |" not in done.stdout  # no evaluation needed


def test_compare_evaluates_a_policy_that_differs_from_the_shipped_one(uninterrupted,
                                                                      tmp_path: Path) -> None:
    train("-m", "diffdrive_zoo", "compare", str(uninterrupted / "model.zip"), "--episodes",
          "1", "--out", str(tmp_path))
    report = json.loads((tmp_path / "compare.json").read_text())
    assert report["shipped"].endswith("ppo_diffdrive.zip")  # DiffDriveLine-v0's
    assert not report["bitwise_equal"] and report["weights"]["largest_difference"] > 0
    assert set(report["evaluation"]) == {"shipped", "this model"}
    assert all(row["episodes"] == 2 for row in report["evaluation"].values())
    text = (tmp_path / "compare.md").read_text()
    assert "network weights: differ" in text and "| shipped |" in text


def test_every_checkpoint_and_best_load_as_agents(uninterrupted) -> None:
    """Taken every 2048 steps and at the end, rotated to the newest two; each, and
    best/, is a model with its statistics and JSON beside it, which PPOAgent loads as it
    is and which acts as the model does."""
    from stable_baselines3 import PPO

    kept = checkpoints.checkpoints(uninterrupted / checkpoints.CHECKPOINT_DIR)
    assert [c.steps for c in kept] == [6144, 8192]
    assert sorted(p.name for p in kept[0].directory.iterdir()) == sorted(
        p.name for c in kept for p in c.files())
    env = gym.make(diffdrive_gym.ENV_ID)
    obs, _ = env.reset(seed=1)
    models = [c.model for c in kept] + [uninterrupted / "best" / "best_model.zip"]
    for model_path in models:
        agent = make_agent("ppo", env=env, model_path=model_path)
        with open(checkpoints.stats_beside(model_path), "rb") as handle:
            normalizer = pickle.load(handle)
        expected, _ = PPO.load(model_path, device="cpu").predict(
            normalizer.normalize_obs(obs[None]), deterministic=True)
        np.testing.assert_allclose(agent.act(obs), np.clip(expected[0], -1, 1), atol=1e-6)
        metadata = json.loads(model_path.with_suffix(".json").read_text())
        assert metadata["env_id"] == diffdrive_gym.ENV_ID and metadata["num_timesteps"] > 0


def test_a_second_training_in_the_same_directory_is_refused(tmp_path: Path) -> None:
    with file_lock(tmp_path / LOCK_FILE, wait=False), \
            pytest.raises(SystemExit, match="another training is running"):
        train_ppo.train(train_ppo.parse_args([*RUN[1:], "--out", str(tmp_path)]))


def test_resume_takes_the_runs_own_settings(tmp_path: Path, capsys) -> None:
    with pytest.raises(SystemExit) as exit_:
        train_ppo.parse_args(["--resume", str(tmp_path), "--seed", "4"])
    assert exit_.value.code == 2 and "--seed" in capsys.readouterr().err
    with pytest.raises(SystemExit, match="train_args.json"):
        train_ppo.train(train_ppo.parse_args(["--resume", str(tmp_path)]))


def test_the_learning_rate_never_goes_below_the_schedules_end(tmp_path: Path) -> None:
    """``lin_1e-3`` with a budget SB3 overshoots by most of a rollout (3000 steps run as
    4096): the last update's learning rate, which the saved optimiser holds, is 0 (it was
    1e-3 x (1 - 4096/3000) = -3.7e-4); the first one's, in TensorBoard, on the line."""
    config = tmp_path / "ppo.yml"
    config.write_text(DEFAULT_CONFIG.read_text().replace(
        "learning_rate: !!float 1e-3", "learning_rate: lin_1e-3", 1))
    out = tmp_path / "run"
    train(*RUN[:2], "3000", *RUN[3:], "--config", str(config), "--out", str(out))
    assert json.loads((out / "train_summary.json").read_text())["timesteps"] == 4096
    with zipfile.ZipFile(out / "model.zip") as archive:
        optimizer = torch.load(io.BytesIO(archive.read("policy.optimizer.pth")),
                               map_location="cpu")
    assert optimizer["param_groups"][0]["lr"] == 0.0
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    (run_dir,) = (out / "tb").iterdir()
    events = EventAccumulator(str(run_dir))
    events.Reload()
    rates = [event.value for event in events.Scalars("train/learning_rate")]
    assert rates == pytest.approx([1e-3 * (1 - 2048 / 3000)])  # SB3 logs all but the last
