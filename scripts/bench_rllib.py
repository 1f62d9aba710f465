"""RLlib sampling: throughput with 2 env runners against 1 (same run), and a profile.

    python scripts/bench_rllib.py --out runs/bench_rllib          # 2 runners x 64 envs

One Algorithm with two remote env runners (1 CPU each, native vector env). Sampling
``--steps`` env steps per runner is timed on runner 1 alone and on both at once,
alternating (ABAB...) so a change in the machine's load hits both alike; the ratio of
their env steps/s is the scaling. Then runner 1 samples under cProfile, which splits its
time into the project's vector env (``LineTrackingVectorEnv.step``/``reset``), RLlib's
info wrapper and the rest (RLModule inference, connectors, episode bookkeeping).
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

from diffdrive_gym import rllib as drl  # noqa: E402

ENV_FILE = "line_tracking_vector.py"


def sample_steps(runner: Any, steps: int) -> int:
    """Inside an env runner: sample ``steps`` env steps, return how many were taken."""
    return sum(len(episode) for episode in runner.sample(num_timesteps=steps))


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

        def timed(worker_ids: list[int]) -> tuple[int, float]:
            start = time.perf_counter()
            counts = group.foreach_env_runner(lambda r: sample_steps(r, args.steps),
                                              remote_worker_ids=worker_ids,
                                              local_env_runner=False)
            return sum(counts), time.perf_counter() - start

        timed(ids)  # warm-up: first resets, numba caches, module weights
        one = {"steps": 0, "s": 0.0}
        two = {"steps": 0, "s": 0.0}
        for _ in range(args.repeats):
            for tally, worker_ids in ((one, ids[:1]), (two, ids)):
                steps, seconds = timed(worker_ids)
                tally["steps"] += steps
                tally["s"] += seconds
        rate_one, rate_two = one["steps"] / one["s"], two["steps"] / two["s"]
        profile = group.foreach_env_runner(lambda r: profile_sample(r, args.steps),
                                           remote_worker_ids=ids[:1],
                                           local_env_runner=False)[0]
        algo.stop()
    finally:
        ray.shutdown()
    return {
        "cpu_count": os.cpu_count(), "ray_cpus": 2,
        "load_average_1min": os.getloadavg()[0],
        "envs_per_runner": args.envs_per_runner, "steps_per_call": args.steps,
        "repeats": args.repeats,
        "one_runner_steps_per_s": rate_one, "two_runners_steps_per_s": rate_two,
        "scaling_2_vs_1": rate_two / rate_one,
        "profile": profile,
        "env_share_of_sampling": profile["env_s"] / profile["total_s"],
        "wrapper_share_of_sampling": profile["wrapper_s"] / profile["total_s"],
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--envs-per-runner", type=int, default=64)
    parser.add_argument("--steps", type=int, default=8192, help="env steps per runner call")
    parser.add_argument("--repeats", type=int, default=4)
    parser.add_argument("--out", type=Path, default=Path("runs/bench_rllib"))
    args = parser.parse_args(argv)
    result = bench(args)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "bench.json").write_text(json.dumps(result, indent=2))
    print(json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
