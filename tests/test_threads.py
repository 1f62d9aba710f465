"""The vector env's step split over threads (``RobotBatch.threads``,
``DIFFDRIVE_GYM_THREADS``): bitwise the serial step, safe as a process's first call, and
its setting validated."""

import os
import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest

import diffdrive_gym  # noqa: F401 - registers the ids
from diffdrive_gym.engine.batch import MIN_THREAD_ROWS, THREADS_ENV_VAR, default_threads

N = 2 * MIN_THREAD_ROWS  # the smallest batch that steps in two blocks


def vector_env(env_id: str, threads: int):
    venv = gym.make_vec(env_id, num_envs=N, vectorization_mode="vector_entry_point")
    venv.unwrapped.batch.threads = threads
    return venv


@pytest.mark.parametrize("env_id", ["DiffDriveLine-v1", "DiffDriveLineRandomized-v1",
                                    "DiffDrivePath-v1"])
def test_the_threaded_step_is_bitwise_the_serial_step(env_id: str) -> None:
    serial, threaded = vector_env(env_id, 1), vector_env(env_id, 2)
    assert len(threaded.unwrapped.batch._blocks) == 2
    for a, b in zip(serial.reset(seed=3)[:1], threaded.reset(seed=3)[:1], strict=True):
        np.testing.assert_array_equal(a, b)
    rng = np.random.default_rng(0)
    ended = 0
    for _ in range(420):  # random actions end episodes early; 400 steps truncate the rest
        actions = rng.uniform(-1.0, 1.0, (N, 2)).astype(np.float32)
        one, two = serial.step(actions), threaded.step(actions)
        for a, b in zip(one[:4], two[:4], strict=True):
            np.testing.assert_array_equal(a, b)
        np.testing.assert_array_equal(one[4]["pose"], two[4]["pose"])
        ended += int(np.sum(one[2] | one[3]))
    assert ended > N  # the comparison went through autoresets
    serial.close()
    threaded.close()


FIRST_STEP_THREADED = """\
import gymnasium as gym, numpy as np
import diffdrive_gym
venv = gym.make_vec("DiffDriveLine-v1", num_envs={n}, vectorization_mode="vector_entry_point")
assert venv.unwrapped.batch.threads == 2
venv.reset(seed=0)
obs = venv.step(np.zeros(({n}, 2), dtype=np.float32))[0]
assert np.isfinite(obs).all()
print("stepped")
"""


def test_a_process_whose_first_step_is_threaded_steps() -> None:
    """Both threads reach the not yet loaded step entry point at once: one loads it, the
    other waits (it used to fail with numba's "compilation disabled" and purge the cache)."""
    env = {**os.environ, THREADS_ENV_VAR: "2"}
    for _ in range(2):
        done = subprocess.run([sys.executable, "-c", FIRST_STEP_THREADED.format(n=N)],
                              env=env, capture_output=True, text=True, timeout=300)
        assert done.returncode == 0, done.stderr
        assert done.stdout.strip() == "stepped"


@pytest.mark.parametrize("value", ["0", "-2", "two", "1.5"])
def test_the_threads_variable_must_be_a_positive_integer(monkeypatch, value: str) -> None:
    monkeypatch.setenv(THREADS_ENV_VAR, value)
    with pytest.raises(ValueError, match=THREADS_ENV_VAR):
        default_threads()


def test_threads_must_be_a_positive_integer() -> None:
    venv = vector_env("DiffDriveLine-v1", 1)
    with pytest.raises(ValueError, match="threads"):
        venv.unwrapped.batch.threads = 0
    venv.close()
