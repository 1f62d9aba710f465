"""Record episodes of every tracking id but DiffDriveLine-v0 (which ``line_v0_cbc96de.npz``
covers): two seeded single-env episodes each (random paths on the path ids) and one on
the sine lane given as waypoints (path ids), then a 4-env vector run of 450 steps with
NEXT_STEP autoresets. Run at revision 2df034a, before the task engine, to write
``tracking_ids_2df034a.npz`` (``python tests/data/record_tracking_ids.py OUT``);
``tests/test_golden.py`` runs :func:`record` on the current tree and compares."""

from __future__ import annotations

import sys

import gymnasium as gym
import numpy as np

import diffdrive_gym  # noqa: F401
from diffdrive_gym.tasks.path import geometry as paths

IDS = ("DiffDriveLine-v1", "DiffDriveLineRandomized-v1", "DiffDrivePath-v0",
       "DiffDrivePath-v1", "DiffDrivePathRandomized-v1")


def cases(env_id: str) -> list[tuple[int, dict | None]]:
    """(seed, reset options) of the single-env episodes of ``env_id``."""
    given = [(3, {"path": paths.sine_lane_waypoints()})] if "Path" in env_id else []
    return [(0, None), (11, None), *given]


def record(env_id: str) -> dict[str, np.ndarray]:
    """The recorded arrays of ``env_id``, keyed ``<id>/<case>/<what>`` and ``<id>/vec/<what>``."""
    out = {}
    for case, (seed, options) in enumerate(cases(env_id)):
        env = gym.make(env_id)
        obs, _ = env.reset(seed=seed, options=options)
        rng = np.random.default_rng(seed)
        observations, rewards, errors = [obs], [], []
        for _ in range(400):
            action = np.clip(rng.normal(0.45, 0.3, 2), -1, 1).astype(np.float32)
            obs, reward, terminated, truncated, info = env.step(action)
            observations.append(obs)
            rewards.append(reward)
            errors.append([info["cross_track_error"], info["heading_error"], info["progress"]])
            if terminated or truncated:
                break
        key = f"{env_id}/{case}"
        out[f"{key}/obs"], out[f"{key}/reward"] = np.array(observations), np.array(rewards)
        out[f"{key}/errors"] = np.array(errors)
    venv = gym.make_vec(env_id, num_envs=4)
    obs, _ = venv.reset(seed=5)
    rng = np.random.default_rng(5)
    observations, rewards, ended = [obs], [], []
    for _ in range(450):
        obs, reward, terminated, truncated, _ = venv.step(
            np.clip(rng.normal(0.5, 0.6, (4, 2)), -1, 1))
        observations.append(obs)
        rewards.append(reward)
        ended.append(terminated | truncated)
    out[f"{env_id}/vec/obs"] = np.array(observations)
    out[f"{env_id}/vec/reward"] = np.array(rewards)
    out[f"{env_id}/vec/ended"] = np.array(ended)
    return out


if __name__ == "__main__":
    np.savez_compressed(sys.argv[1], **{k: v for env_id in IDS for k, v in record(env_id).items()})
