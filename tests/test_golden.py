"""The term-based envs equal the envs of earlier revisions bit for bit.

``tests/data/line_v0_cbc96de.npz`` was recorded by ``tests/data/record_line_v0.py`` at
revision cbc96de, before the env was made of named terms: three single-env episodes
(random actions, the post's case with a termination) and a 4-env vector run with
NEXT_STEP autoresets. The shipped v0 policy and every figure measured on the old env
stay valid only if these match exactly. ``tests/data/tracking_ids_2df034a.npz`` holds the
other line and path ids' episodes, recorded at revision 2df034a by
``tests/data/record_tracking_ids.py``, which the test below runs again.
"""

import importlib.util
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import diffdrive_gym  # noqa: F401

GOLDEN = np.load(Path(__file__).parent / "data" / "line_v0_cbc96de.npz")
CASES = [(0, None), (7, {"motor_constants": (1.0, 0.99), "initial_pose": (0.0, 0.0, 0.0)}),
         (123, None)]


@pytest.mark.parametrize("case", range(len(CASES)))
def test_single_env_matches_the_recorded_episode(case: int) -> None:
    seed, options = CASES[case]
    env = gym.make("DiffDriveLine-v0")
    obs, _ = env.reset(seed=seed, options=options)
    rng = np.random.default_rng(seed)
    observations, rewards, dones, errors = [obs], [], [], []
    for _ in range(400):
        action = (np.array([0.5, 0.5], np.float32) if case == 1 else
                  np.clip(rng.normal(0.45, 0.3, 2), -1, 1).astype(np.float32))
        obs, reward, terminated, truncated, info = env.step(action)
        observations.append(obs)
        rewards.append(reward)
        dones.append([terminated, truncated])
        errors.append([info["cross_track_error"], info["heading_error"], info["speed"]])
        if terminated or truncated:
            break
    np.testing.assert_array_equal(np.array(observations), GOLDEN[f"obs_{case}"])
    np.testing.assert_array_equal(np.array(rewards), GOLDEN[f"reward_{case}"])
    np.testing.assert_array_equal(np.array(dones), GOLDEN[f"done_{case}"])
    np.testing.assert_array_equal(np.array(errors), GOLDEN[f"errors_{case}"])


def test_vector_env_matches_the_recorded_run() -> None:
    venv = gym.make_vec("DiffDriveLine-v0", num_envs=4)
    obs, _ = venv.reset(seed=5)
    rng = np.random.default_rng(5)
    observations, rewards, terminated, truncated = [obs], [], [], []
    for _ in range(300):
        obs, reward, term, trunc, _ = venv.step(np.clip(rng.normal(0.5, 0.6, (4, 2)), -1, 1))
        observations.append(obs)
        rewards.append(reward)
        terminated.append(term)
        truncated.append(trunc)
    assert GOLDEN["vec_terminated"].sum() > 0, "the recording includes autoresets"
    np.testing.assert_array_equal(np.array(observations), GOLDEN["vec_obs"])
    np.testing.assert_array_equal(np.array(rewards), GOLDEN["vec_reward"])
    np.testing.assert_array_equal(np.array(terminated), GOLDEN["vec_terminated"])
    np.testing.assert_array_equal(np.array(truncated), GOLDEN["vec_truncated"])


def _recorder():
    """``tests/data/record_tracking_ids.py``, the recorder of the other tracking ids."""
    path = Path(__file__).parent / "data" / "record_tracking_ids.py"
    spec = importlib.util.spec_from_file_location("record_tracking_ids", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


RECORDER = _recorder()
TRACKING_GOLDEN = np.load(Path(__file__).parent / "data" / "tracking_ids_2df034a.npz")


@pytest.mark.parametrize("env_id", RECORDER.IDS)
def test_tracking_ids_match_the_episodes_recorded_before_the_task_engine(env_id: str) -> None:
    """Every other tracking id, recorded at revision 2df034a (before the task engine, the
    path rows' new layout and the compiled path integration): random and given paths,
    realism draws, a vector run through autoresets, bit for bit."""
    recorded = {k: v for k, v in TRACKING_GOLDEN.items() if k.startswith(f"{env_id}/")}
    now = RECORDER.record(env_id)
    assert sorted(now) == sorted(recorded)
    assert recorded[f"{env_id}/vec/ended"].any(), "the recording includes autoresets"
    for key, value in now.items():
        np.testing.assert_array_equal(value, recorded[key], err_msg=key)
