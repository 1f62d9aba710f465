"""``threads``: the vector env's step split over threads (``RobotBatch.threads``, the
environment variable ``DIFFDRIVE_GYM_THREADS``) against the serial step, on the line,
randomised line and path tasks at N = 1024, after checking the two are bitwise equal;
then the compiled step alone (``RobotBatch.step``, no resets, observations or infos)
the same way, and the vector env's time per step outside it, which stays serial.
Target: the line task at N = 1024 at least 1.8x the serial speed on 2 cores (met only
when the machine has its second core free: the load average is printed beside it)."""

from __future__ import annotations

import os
import statistics

import numpy as np

from benchmarks.harness import Context, rate_per_second, section

IDS = ("DiffDriveLine-v1", "DiffDriveLineRandomized-v1", "DiffDrivePath-v1")
N = 1024


def vector_env(env_id: str, threads: int):
    """The N = 1024 vector env of ``env_id`` stepping in ``threads`` threads, reset (seed 0)."""
    import gymnasium as gym

    venv = gym.make_vec(env_id, num_envs=N, vectorization_mode="vector_entry_point")
    venv.unwrapped.batch.threads = threads
    venv.reset(seed=0)
    return venv


def check_bitwise(serial, threaded, steps: int) -> None:
    """Both envs fed the same random actions: every returned array equal, or RuntimeError."""
    rng = np.random.default_rng(0)
    for step in range(steps):
        actions = rng.uniform(-1.0, 1.0, (N, 2)).astype(np.float32)
        for a, b in zip(serial.step(actions)[:4], threaded.step(actions)[:4], strict=True):
            if not np.array_equal(a, b):
                raise RuntimeError(f"the threaded step differs from the serial one at step {step}")


@section("threads", "vector env at N = 1024: the step in 2 threads vs the serial step")
def bench_threads(ctx: Context) -> None:
    report = ctx.report
    budget = 0.3 if ctx.quick else 1.0
    threads = 2
    actions = np.full((N, 2), 0.5, dtype=np.float32)
    actions_f64 = actions.astype(np.float64)  # what the vector env hands the batch
    for env_id in IDS:
        serial, threaded = vector_env(env_id, 1), vector_env(env_id, threads)
        check_bitwise(serial, threaded, 50 if ctx.quick else 450)  # past the time limit
        rates: dict[int, list[float]] = {1: [], threads: []}
        for _ in range(ctx.repeats(7, 3)):  # interleaved, so load changes hit both alike
            for count, venv in ((1, serial), (threads, threaded)):
                rates[count].append(rate_per_second(lambda v=venv: v.step(actions), N, budget))
        one, two = statistics.median(rates[1]), statistics.median(rates[threads])
        report.value(f"{env_id}: serial", one, "env-steps/s")
        report.value(f"{env_id}: {threads} threads", two, "env-steps/s",
                     "bitwise equal to the serial step (checked over 450 steps)")
        report.ratio(f"{env_id}: {threads} threads / serial", two, one,
                     baseline="the same env stepping serially, same run",
                     target=1.8 if env_id == IDS[0] else None)
        alone: dict[int, list[float]] = {1: [], threads: []}
        for _ in range(ctx.repeats(7, 3)):
            for count, venv in ((1, serial), (threads, threaded)):
                batch = venv.unwrapped.batch
                alone[count].append(rate_per_second(lambda b=batch: b.step(actions_f64), N,
                                                    budget))
        one_alone, two_alone = statistics.median(alone[1]), statistics.median(alone[threads])
        report.ratio(f"{env_id}: compiled step alone, {threads} threads / serial", two_alone,
                     one_alone, baseline="RobotBatch.step serially, same run")
        report.value(f"{env_id}: vector step outside the compiled one", 1e6 * N / one
                     - 1e6 * N / one_alone, "us", "per step, serial: resets, observations, "
                     "infos (the threaded env's: "
                     f"{1e6 * N / two - 1e6 * N / two_alone:.0f} us)")
        serial.close()
        threaded.close()
    report.note(f"1-min load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores: "
                "the second thread needs a free core")
