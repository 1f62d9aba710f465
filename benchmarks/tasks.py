"""``tasks``: the step cost at N = 1024 of the path task and of the realism options
(``DiffDriveLineRandomized-v1``) against the plain line task, whole episodes; the cost is
the process's CPU time (the step is serial here), which other jobs on the machine move
far less than the wall time (printed beside it). Then where the extra cost lies: the
path task's step without resets, and each realism option alone."""

from __future__ import annotations

import statistics
import time

import numpy as np

from benchmarks.harness import Context, median_seconds, section

RUNNING = {"max_cross_track": 100.0, "max_heading_error": 3.2}
"""A fixed action drives off a curved path within seconds; these wide limits keep every
task's episodes running to the 400-step time limit, so all pay the same share of resets."""


def vector_env(env_id: str, n: int, **kwargs):
    """The ``n``-env vector env of ``env_id`` with :data:`RUNNING` limits, reset (seed 0)."""
    import gymnasium as gym

    venv = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point",
                        **RUNNING, **kwargs)
    venv.reset(seed=0)
    return venv


def step_rates(envs: dict, actions: np.ndarray, steps: int, repeats: int
               ) -> tuple[dict[str, float], dict[str, float]]:
    """Median env-steps per wall second and per CPU second of each vector env over
    ``steps`` steps, the envs interleaved so load changes hit all alike. The CPU time of
    this (single-threaded) process is the step's cost; the wall time moves with other
    jobs on a shared machine."""
    n = len(actions)
    wall: dict[str, list[float]] = {name: [] for name in envs}
    cpu: dict[str, list[float]] = {name: [] for name in envs}
    for _ in range(repeats):
        for name, venv in envs.items():
            start, start_cpu = time.perf_counter(), time.process_time()
            for _ in range(steps):
                venv.step(actions)
            wall[name].append(n * steps / (time.perf_counter() - start))
            cpu[name].append(n * steps / (time.process_time() - start_cpu))
    return ({name: statistics.median(values) for name, values in wall.items()},
            {name: statistics.median(values) for name, values in cpu.items()})


@section("tasks", "step cost at N = 1024: path task and realism options vs the plain line task")
def bench_tasks(ctx: Context) -> None:
    report = ctx.report
    n = 1024
    actions = np.full((n, 2), 0.5, dtype=np.float32)
    ids = ("DiffDriveLine-v1", "DiffDrivePath-v1", "DiffDriveLineRandomized-v1")
    envs = {env_id: vector_env(env_id, n) for env_id in ids}
    # Each measurement is one whole episode (400 steps, then every env restarts at once),
    # so every task pays its share of resets: a path is drawn and packed per episode.
    episode = 400
    medians, cpu = step_rates(envs, actions, episode, ctx.repeats(3, 2))
    for env_id, venv in envs.items():
        report.value(f"{env_id}, N = 1024", medians[env_id], "env-steps/s",
                     f"{venv.unwrapped.batch.n_substeps} RK4 substeps; per CPU second: "
                     f"{cpu[env_id]:,.0f}")
    line, path, realism = (cpu[env_id] for env_id in ids)
    report.ratio("1.3 / (path cost / line cost)", 1.3 * path, line,
                 baseline="target: the path task within 1.3x of the line task (CPU time)",
                 target=1.0)
    report.value("path cost / line cost, CPU time", line / path, "x")
    report.value("path cost / line cost, wall time", medians[ids[0]] / medians[ids[1]], "x",
                 "moves with the machine's load")
    rng = np.random.default_rng(0)
    for env_id in ids[:2]:
        batch = envs[env_id].unwrapped.batch
        reset = median_seconds(lambda b=batch: b.reset_row(0, rng, {}), ctx.repeats(50, 20))
        report.value(f"{env_id}: one episode reset", reset * 1e6, "us",
                     "the path task draws and packs a random path")
    report.ratio("1.2 / (randomized cost / plain cost)", 1.2 * realism, line,
                 baseline="target: noise, delay, parameter ranges within 1.2x (CPU time)",
                 target=1.0)
    report.value("randomized cost / plain cost, CPU time", line / realism, "x")
    report.value("randomized cost / plain cost, wall time", medians[ids[0]] / medians[ids[2]],
                 "x", "moves with the machine's load")
    for env in envs.values():
        env.close()
    bench_task_parts(ctx, actions, episode)


def bench_task_parts(ctx: Context, actions: np.ndarray, episode: int) -> None:
    """Where the extra cost comes from: the path task without resets (one episode longer
    than the measurement) and each realism option of DiffDriveLineRandomized-v1 alone,
    against the plain line in the same way (CPU time, N = 1024)."""
    from diffdrive_gym.tasks.tracking.task import LOW_COST_ROBOT

    n = len(actions)
    report = ctx.report
    long = {"max_episode_steps": 100 * episode}
    envs = {"line": vector_env("DiffDriveLine-v1", n, **long),
            "path": vector_env("DiffDrivePath-v1", n, **long)}
    _, rates = step_rates(envs, actions, episode // 2, ctx.repeats(3, 2))
    report.value("path cost / line cost, without resets", rates["line"] / rates["path"], "x",
                 "the step alone; the difference to the figure above is the resets")
    for venv in envs.values():
        venv.close()
    spread = ("param_ranges", "motor_constant_range")
    parts = {
        "line": {},
        "observation noise": {"observation_noise": LOW_COST_ROBOT["observation_noise"]},
        "action delay": {"action_delay": LOW_COST_ROBOT["action_delay"]},
        "parameter spread": {key: LOW_COST_ROBOT[key] for key in spread},
    }
    envs = {name: vector_env("DiffDriveLine-v1", n, **kwargs) for name, kwargs in parts.items()}
    _, rates = step_rates(envs, actions, episode, ctx.repeats(3, 2))
    for name in list(parts)[1:]:
        report.value(f"line with {name} only / plain line, CPU time",
                     rates["line"] / rates[name], "x",
                     f"{envs[name].unwrapped.batch.n_substeps} RK4 substeps")
    for venv in envs.values():
        venv.close()


