"""RLlib sampling: throughput with 2 env runners against 1 (same run), and a profile.

    python scripts/bench_rllib.py --out runs/bench_rllib          # 2 runners x 64 envs

One Algorithm with two remote env runners (1 CPU each, native vector env). Sampling
``--steps`` env steps per runner is timed on runner 1 alone and on both at once,
alternating (ABAB...) so a change in the machine's load hits both alike; the ratio of
their env steps/s is the scaling. Then runner 1 samples under cProfile, which splits its
time into the project's vector env (``DiffDriveLineVectorEnv.step``/``reset``), RLlib's
info wrapper and the rest (RLModule inference, connectors, episode bookkeeping), and once
more with only the env's step/reset timed (perf_counter): cProfile's per-call overhead
weighs on RLlib's many small Python calls, not on the compiled env, so the timed share is
the undistorted one. The machine is shared: two plain CPU-bound processes, timed before
and after, give the best 2-vs-1 ratio the machine allowed meanwhile (``machine_ceiling``).
Writes ``bench.json`` to --out (with the machine's CPU count and load).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path
from typing import Any

for _var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
    os.environ.setdefault(_var, "1")
os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")

from diffdrive_gym.integrations import rllib as drl  # noqa: E402

ENV_FILE = "line_tracking_vector.py"


def sample_steps(runner: Any, steps: int) -> tuple[int, float, float]:
    """Inside an env runner: sample ``steps`` env steps; (steps taken, CPU s, wall s)."""
    cpu, wall = time.process_time(), time.perf_counter()
    taken = sum(len(episode) for episode in runner.sample(num_timesteps=steps))
    return taken, time.process_time() - cpu, time.perf_counter() - wall


def profile_sample(runner: Any, steps: int) -> dict[str, float]:
    """Inside an env runner: cProfile one ``sample``; seconds by where they were spent."""
    import cProfile
    import pstats

    profiler = cProfile.Profile()
    start = time.perf_counter()
    profiler.enable()
    runner.sample(num_timesteps=steps)
    profiler.disable()
    total = time.perf_counter() - start
    env = wrapper = 0.0
    for (path, _, name), (_, _, _, cumulative, _) in pstats.Stats(profiler).stats.items():
        if path.endswith(ENV_FILE) and name in ("step", "reset"):
            env += cumulative
        elif name in ("step", "reset") and "dict_info_to_list" in path:
            wrapper += cumulative
    return {"total_s": total, "env_s": env, "wrapper_s": max(wrapper - env, 0.0)}


def timed_env_share(runner: Any, steps: int) -> dict[str, float]:
    """Inside an env runner: one ``sample`` with the vector env's step/reset timed by
    perf_counter (no profiler overhead, which inflates RLlib's many small Python calls
    far more than the compiled env); seconds in the env and in all of ``sample``."""
    env = runner.env.unwrapped
    spent = [0.0]

    def timed(method: Any) -> Any:
        def call(*args: Any, **kwargs: Any) -> Any:
            start = time.perf_counter()
            try:
                return method(*args, **kwargs)
            finally:
                spent[0] += time.perf_counter() - start
        return call

    env.step, env.reset = timed(env.step), timed(env.reset)
    try:
        start = time.perf_counter()
        runner.sample(num_timesteps=steps)
        total = time.perf_counter() - start
    finally:
        del env.step, env.reset  # back to the class's methods
    return {"total_s": total, "env_s": spent[0]}


ABLATIONS = {
    "default": {},
    "normalize_actions=True": {"normalize_actions": True},
    "gym_env_vectorize_mode=sync": {"vectorize_mode": "sync"},
}


def one_runner_rates(args: argparse.Namespace, rounds: int = 3) -> dict[str, float]:
    """Env steps/s of one runner's ``sample`` per setting in ``ABLATIONS`` (one Algorithm
    each, all alive at once, measured in turns so load changes hit them alike)."""
    algos = {name: drl.ppo_config(num_env_runners=0, envs_per_runner=args.envs_per_runner,
                                  seed=0, episode_stats=False, **kwargs).build_algo()
             for name, kwargs in ABLATIONS.items()}
    steps = dict.fromkeys(algos, 0)
    seconds = dict.fromkeys(algos, 0.0)
    for algo in algos.values():  # warm-up
        sample_steps(algo.env_runner, args.steps)
    for _ in range(rounds):
        for name, algo in algos.items():
            taken, _, wall = sample_steps(algo.env_runner, args.steps)
            steps[name] += taken
            seconds[name] += wall
    for algo in algos.values():
        algo.stop()
    return {name: steps[name] / seconds[name] for name in algos}


BURN = ("import time\nend = time.perf_counter() + {s}\nn = 0\n"
        "while time.perf_counter() < end:\n    n += 1\nprint(n)")


def machine_ceiling(seconds: float = 2.0) -> float:
    """How much more work two CPU-bound processes do than one, right now (<= 2.0):
    the best 2-vs-1 scaling this shared machine allows at the time of the measurement."""
    import subprocess

    def burn(n: int) -> int:
        procs = [subprocess.Popen([sys.executable, "-c", BURN.format(s=seconds)],
                                  stdout=subprocess.PIPE, text=True) for _ in range(n)]
        return sum(int(proc.communicate()[0]) for proc in procs)

    return burn(2) / burn(1)


def bench(args: argparse.Namespace) -> dict[str, Any]:
    import ray

    ray.init(num_cpus=2, runtime_env=drl.runtime_env(), include_dashboard=False,
             log_to_driver=False)
    try:
        config = drl.ppo_config(num_env_runners=2, envs_per_runner=args.envs_per_runner,
                                seed=0, episode_stats=False)
        algo = config.build_algo()
        group = algo.env_runner_group
        ids = group.healthy_worker_ids()
        assert len(ids) == 2, ids

        def timed(worker_ids: list[int]) -> tuple[int, float, float, float]:
            start = time.perf_counter()
            calls = group.foreach_env_runner(lambda r: sample_steps(r, args.steps),
                                             remote_worker_ids=worker_ids,
                                             local_env_runner=False)
            return (sum(c[0] for c in calls), time.perf_counter() - start,
                    sum(c[1] for c in calls), sum(c[2] for c in calls))

        timed(ids)  # warm-up: first resets, numba caches, module weights
        ceilings = [machine_ceiling()]
        one = {"steps": 0, "s": 0.0, "cpu_s": 0.0, "runner_wall_s": 0.0}
        two = dict(one)
        for _ in range(args.repeats):
            for tally, worker_ids in ((one, ids[:1]), (two, ids)):
                for key, value in zip(("steps", "s", "cpu_s", "runner_wall_s"),
                                      timed(worker_ids), strict=True):
                    tally[key] += value
        ceilings.append(machine_ceiling())
        rate_one, rate_two = one["steps"] / one["s"], two["steps"] / two["s"]
        profile = group.foreach_env_runner(lambda r: profile_sample(r, args.steps),
                                           remote_worker_ids=ids[:1],
                                           local_env_runner=False)[0]
        timers = group.foreach_env_runner(lambda r: timed_env_share(r, args.steps),
                                          remote_worker_ids=ids[:1],
                                          local_env_runner=False)[0]
        algo.stop()
        ablations = one_runner_rates(args) if args.ablations else {}
    finally:
        ray.shutdown()
    return {
        "one_runner_ablations_steps_per_s": ablations,
        "cpu_count": os.cpu_count(), "ray_cpus": 2,
        "load_average_1min": os.getloadavg()[0],
        "envs_per_runner": args.envs_per_runner, "steps_per_call": args.steps,
        "repeats": args.repeats,
        "one_runner_steps_per_s": rate_one, "two_runners_steps_per_s": rate_two,
        "scaling_2_vs_1": rate_two / rate_one,
        "machine_ceiling_2_vs_1": sum(ceilings) / len(ceilings),  # two plain CPU burners
        "scaling_of_ceiling": rate_two / rate_one / (sum(ceilings) / len(ceilings)),
        # the share of a core each runner got while sampling (1.0: a core of its own);
        # below 1 with two runners, other processes held part of the two cores
        "cpu_per_runner_alone": one["cpu_s"] / one["runner_wall_s"],
        "cpu_per_runner_both": two["cpu_s"] / two["runner_wall_s"],
        "profile": profile,
        "env_share_of_sampling_cprofile": profile["env_s"] / profile["total_s"],
        "wrapper_share_of_sampling_cprofile": profile["wrapper_s"] / profile["total_s"],
        "timers": timers,
        "env_share_of_sampling_timed": timers["env_s"] / timers["total_s"],
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--envs-per-runner", type=int, default=64)
    parser.add_argument("--steps", type=int, default=8192, help="env steps per runner call")
    parser.add_argument("--repeats", type=int, default=4)
    parser.add_argument("--ablations", action="store_true",
                        help="also: one runner with normalize_actions / sync vectorisation")
    parser.add_argument("--out", type=Path, default=Path("runs/bench_rllib"))
    args = parser.parse_args(argv)
    result = bench(args)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "bench.json").write_text(json.dumps(result, indent=2))
    print(json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
