"""``threads``: the vector env's step split over threads (``RobotBatch.threads``, the
environment variable ``DIFFDRIVE_GYM_THREADS``) against the serial step, on the line,
randomised line and path tasks at N = 1024, after checking the two are bitwise equal;
within the same vector steps, the time in the compiled step (``RobotBatch.step``: no
resets, observations or infos) and the time outside it, which stays serial.
Target: the line task at N = 1024 at least 1.8x the serial speed on 2 cores (met only
when the machine has its second core free: the load average is printed beside it)."""

from __future__ import annotations

import os
import statistics
import time

import numpy as np

from benchmarks.harness import Context, section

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


class TimedBatch:
    """Wraps a batch's ``step`` to add up the wall time spent in it (the compiled step,
    threaded or not), while the vector env around it runs as usual."""

    def __init__(self, venv) -> None:
        self.batch = venv.unwrapped.batch
        self.step = self.batch.step
        self.seconds = 0.0
        self.batch.step = self.timed_step

    def timed_step(self, *args, **kwargs) -> None:
        start = time.perf_counter()
        self.step(*args, **kwargs)
        self.seconds += time.perf_counter() - start


def timed_steps(venv, timer: TimedBatch, actions: np.ndarray, budget: float
                ) -> tuple[float, float]:
    """(seconds per vector step, seconds per step inside the compiled step), stepping
    ``venv`` for ``budget`` s."""
    timer.seconds = 0.0
    steps = 0
    start = time.perf_counter()
    while steps < 2 or time.perf_counter() - start < budget:
        venv.step(actions)
        steps += 1
    return (time.perf_counter() - start) / steps, timer.seconds / steps


@section("threads", "vector env at N = 1024: the step in 2 threads vs the serial step")
def bench_threads(ctx: Context) -> None:
    report = ctx.report
    budget = 0.3 if ctx.quick else 1.0
    threads = 2
    actions = np.full((N, 2), 0.5, dtype=np.float32)
    for env_id in IDS:
        serial, threaded = vector_env(env_id, 1), vector_env(env_id, threads)
        check_bitwise(serial, threaded, 50 if ctx.quick else 450)  # past the time limit
        timers = {1: TimedBatch(serial), threads: TimedBatch(threaded)}
        whole: dict[int, list[float]] = {1: [], threads: []}
        inside: dict[int, list[float]] = {1: [], threads: []}
        for _ in range(ctx.repeats(7, 3)):  # interleaved, so load changes hit both alike
            for count, venv in ((1, serial), (threads, threaded)):
                step, compiled = timed_steps(venv, timers[count], actions, budget)
                whole[count].append(step)
                inside[count].append(compiled)
        one, two = (statistics.median(whole[k]) for k in (1, threads))
        one_inside, two_inside = (statistics.median(inside[k]) for k in (1, threads))
        report.value(f"{env_id}: serial", N / one, "env-steps/s")
        report.value(f"{env_id}: {threads} threads", N / two, "env-steps/s",
                     "bitwise equal to the serial step (checked over 450 steps)")
        report.ratio(f"{env_id}: {threads} threads / serial", one, two,
                     baseline="the same env stepping serially, same run",
                     target=1.8 if env_id == IDS[0] else None)
        report.ratio(f"{env_id}: compiled step alone, {threads} threads / serial", one_inside,
                     two_inside, baseline="its time inside the same serial vector steps")
        report.value(f"{env_id}: vector step outside the compiled one, serial",
                     1e6 * (one - one_inside), "us",
                     f"per step: resets, observations, infos ({threads} threads: "
                     f"{1e6 * (two - two_inside):.0f} us)")
        serial.close()
        threaded.close()
    report.note(f"1-min load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores: "
                "the second thread needs a free core")
