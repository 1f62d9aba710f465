"""RL Baselines3 Zoo's own training CLI on the committed YAML (the real client)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import zipfile
from pathlib import Path

from diffdrive_zoo.train_ppo import DEFAULT_CONFIG

REPO = Path(__file__).resolve().parents[1]


def test_rl_zoo_trains_from_the_committed_hyperparameters(tmp_path: Path) -> None:
    """A few thousand steps through ``python -m rl_zoo3.train``: the YAML entry (with its
    env_kwargs and its vec_env_wrappers, the LQR the policy corrects and the command
    history), the Zoo's vectorisation and normalisation, and a saved model that takes the
    observation, the LQR's command and the history."""
    env_id = "DiffDriveLineRandomized-v1"
    command = [sys.executable, "-m", "rl_zoo3.train", "--algo", "ppo", "--env", env_id,
               "--gym-packages", "diffdrive_gym", "--conf-file",
               str(DEFAULT_CONFIG), "-n", "2048", "--seed", "0",
               "--log-folder", str(tmp_path), "--eval-freq", "-1", "--n-eval-envs", "1",
               "--hyperparams", "n_envs:4", "n_steps:256", "batch_size:256"]
    result = subprocess.run(command, capture_output=True, text=True, timeout=600, cwd=tmp_path,
                            env={**os.environ, "OMP_NUM_THREADS": "1"})
    assert result.returncode == 0, result.stdout[-2000:] + result.stderr[-3000:]
    saved = list(tmp_path.rglob(f"{env_id}.zip"))
    assert saved, f"no model saved: {sorted(p.name for p in tmp_path.rglob('*'))[:20]}"
    assert list(tmp_path.rglob("vecnormalize.pkl")), "the YAML's normalize was not applied"
    # Read the saved model's data rather than PPO.load it here: unpickling it imports
    # rl_zoo3, whose import patches gymnasium's TimeLimit for the rest of the process.
    with zipfile.ZipFile(saved[0]) as archive:
        data = json.loads(archive.read("data"))
    assert data["observation_space"]["_shape"] == [12 + 2 + 2 * 3], \
        "the vec_env_wrappers (the LQR's command, the command history) did not reach the model"
