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


@section("tasks", "step cost at N = 1024: path task and realism options vs the plain line task")
def bench_tasks(ctx: Context) -> None:
    import gymnasium as gym

    report = ctx.report
    n = 1024
    actions = np.full((n, 2), 0.5, dtype=np.float32)
    ids = ("DiffDriveLine-v1", "DiffDrivePath-v1", "DiffDriveLineRandomized-v1")
    # A fixed action drives off a curved path within seconds; wide limits keep every task's
    # episodes running to the 400-step time limit, so all pay the same share of resets.
    running = {"max_cross_track": 100.0, "max_heading_error": 3.2}
    envs = {}
    for env_id in ids:
        venv = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point",
                            **running)
        venv.reset(seed=0)
        envs[env_id] = venv
    # Each measurement is one whole episode (400 steps, then every env restarts at once),
    # so every task pays its share of resets: a path is drawn and packed per episode.
    episode = 400
    # The CPU time of this (single-threaded) process is the step's cost; wall time is
    # reported too but moves with other jobs on a shared machine.
    rates: dict[str, list[float]] = {env_id: [] for env_id in ids}
    cpu_rates: dict[str, list[float]] = {env_id: [] for env_id in ids}
    for _ in range(ctx.repeats(3, 2)):  # interleaved, so load changes hit all alike
        for env_id, venv in envs.items():
            start, start_cpu = time.perf_counter(), time.process_time()
            for _ in range(episode):
                venv.step(actions)
            rates[env_id].append(n * episode / (time.perf_counter() - start))
            cpu_rates[env_id].append(n * episode / (time.process_time() - start_cpu))
    medians = {env_id: statistics.median(values) for env_id, values in rates.items()}
    cpu = {env_id: statistics.median(values) for env_id, values in cpu_rates.items()}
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
    bench_task_parts(ctx, running, actions, episode)


def cpu_rates(envs: dict, actions: np.ndarray, steps: int, repeats: int) -> dict[str, float]:
    """Median env-steps per CPU second of each vector env over ``steps`` steps, interleaved."""
    n = len(actions)
    rates: dict[str, list[float]] = {name: [] for name in envs}
    for _ in range(repeats):
        for name, venv in envs.items():
            start = time.process_time()
            for _ in range(steps):
                venv.step(actions)
            rates[name].append(n * steps / (time.process_time() - start))
    return {name: statistics.median(values) for name, values in rates.items()}


def bench_task_parts(ctx: Context, running: dict, actions: np.ndarray, episode: int) -> None:
    """Where the extra cost comes from: the path task without resets (one episode longer
    than the measurement) and each realism option of DiffDriveLineRandomized-v1 alone,
    against the plain line in the same way (CPU time, N = 1024)."""
    import gymnasium as gym

    from diffdrive_gym.tasks.tracking.task import LOW_COST_ROBOT

    n = len(actions)
    report = ctx.report

    def make(env_id: str, **kwargs):
        venv = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point",
                            **running, **kwargs)
        venv.reset(seed=0)
        return venv

    long = {"max_episode_steps": 100 * episode}
    envs = {"line": make("DiffDriveLine-v1", **long), "path": make("DiffDrivePath-v1", **long)}
    rates = cpu_rates(envs, actions, episode // 2, ctx.repeats(3, 2))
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
    envs = {name: make("DiffDriveLine-v1", **kwargs) for name, kwargs in parts.items()}
    rates = cpu_rates(envs, actions, episode, ctx.repeats(3, 2))
    for name in list(parts)[1:]:
        report.value(f"line with {name} only / plain line, CPU time",
                     rates["line"] / rates[name], "x",
                     f"{envs[name].unwrapped.batch.n_substeps} RK4 substeps")
    for venv in envs.values():
        venv.close()


