"""``startup``: wall time of fresh processes with an empty kernel cache (cold) and a filled
one (warm), for ``import diffdrive_gym; simulate(...)`` and for ``gym.make(
"DiffDriveLine-v1")``, reset and step; baselines: a bare interpreter, the post's method
in a fresh process, the floor of any process that runs a cached numba function beside
gymnasium, and the same env start of ``BASELINE_REVISION`` in the same run. Targets:
the env's cold start < 5 s, warm < 0.8 s. The CPU seconds of the child (less sensitive
to other jobs than its wall time) are printed beside each."""

from __future__ import annotations

import statistics
import subprocess
import tempfile
from pathlib import Path

from benchmarks.harness import (
    BASELINE_REVISION,
    Context,
    baseline_tree,
    child_environment,
    empty_directory,
    section,
    time_process,
)

STARTUP_CODE = """\
import json, sys, time
start = time.perf_counter()
import diffdrive_gym
from diffdrive_gym import RobotParams
traj = diffdrive_gym.simulate((24.0, 24.0), 10.0, params=RobotParams(K2=0.99), hub_force="post")
print(json.dumps({"y": float(traj["y"][-1]), "sympy_imported": "sympy" in sys.modules,
                  "in_process_s": time.perf_counter() - start}))
"""

ENV_STARTUP_CODE = """\
import json, resource, sys, time
start = time.perf_counter()
import gymnasium as gym
import diffdrive_gym
env = gym.make("DiffDriveLine-v1")
obs, _ = env.reset(seed=0)
env.step(env.action_space.sample())
usage = resource.getrusage(resource.RUSAGE_SELF)
print(json.dumps({"sympy_imported": "sympy" in sys.modules, "cpu_s": usage.ru_utime
                  + usage.ru_stime, "in_process_s": time.perf_counter() - start,
                  "package": diffdrive_gym.__file__}))
"""

FLOOR_CODE = """\
import json, resource
import gymnasium, numba, numpy as np
@numba.njit("float64(float64[::1])", cache=True)
def total(x):
    return x.sum()
total(np.ones(3))
usage = resource.getrusage(resource.RUSAGE_SELF)
print(json.dumps({"cpu_s": usage.ru_utime + usage.ru_stime}))
"""
"""The floor of a warm start: gymnasium, numba and one cached numba function."""

POST_STARTUP_CODE = """\
import json, sys
from diffdrive_zoo import post_method
xs = post_method.run(post_method.POST_VALUES_K2_099, (24.0, 24.0), 10.0, 1000)
print(json.dumps({{"y": float(xs[-1, 1])}}))
"""


@section("startup", "fresh process: import diffdrive_gym; simulate(drift), cold and warm cache")
def bench_startup(ctx: Context) -> None:
    report = ctx.report
    with tempfile.TemporaryDirectory(prefix="diffdrive_gym_bench_") as tmp:
        cache = Path(tmp)
        env = child_environment(cache)
        bare = statistics.median(time_process("pass", env)[0] for _ in range(ctx.repeats(5, 3)))
        report.value("bare interpreter (python -c pass)", bare, "s")
        cold_times = []
        for _ in range(ctx.repeats(3, 1)):
            empty_directory(cache)
            elapsed, cold_out = time_process(STARTUP_CODE, env)
            cold_times.append(elapsed)
        cold = statistics.median(cold_times)
        report.value("cold: empty kernel cache", cold, "s",
                     f"generate + numba compile (the model's source is shipped); runs "
                     f"{[round(t, 2) for t in cold_times]}")
        warm_runs = [time_process(STARTUP_CODE, env) for _ in range(ctx.repeats(5, 3))]
        warm = statistics.median(t for t, _ in warm_runs)
        report.value("warm: cached kernels", warm, "s",
                     f"in-process import + simulate "
                     f"{statistics.median(o['in_process_s'] for _, o in warm_runs):.3f} s")
        sympy_warm = any(o["sympy_imported"] for _, o in warm_runs)
        report.value("warm process imported sympy", float(sympy_warm), "(0 = no)")
        for _, out in [(None, cold_out), *warm_runs]:
            if abs(out["y"] - (-2.4425)) > 1e-3:
                raise RuntimeError(f"startup child computed y(10 s) = {out['y']}, expected -2.4425")
        post = statistics.median(
            time_process(POST_STARTUP_CODE.format(), env)[0]
            for _ in range(ctx.repeats(3, 1)))
        report.value("post's method in a fresh process", post, "s", "import sympy, build, odeint")
    report.ratio("simulate, warm: 1 s target / warm", 1.0, warm,
                 baseline="target warm < 1 s", target=1.0)
    report.ratio("simulate, cold / warm", cold, warm, baseline="what the disk cache saves")
    report.ratio("post fresh process / warm", post, warm,
                 baseline="the post's method end to end vs warm diffdrive_gym")
    report.ratio("warm / bare interpreter", warm, bare, baseline="python -c pass")
    bench_env_startup(ctx)


def cold_and_warm(ctx: Context, code: str, package_root: Path | None = None,
                  cold_repeats: int | None = None) -> tuple[list, list]:
    """(wall s, child JSON) of cold runs (each on an emptied cache) and warm runs."""
    with tempfile.TemporaryDirectory(prefix="diffdrive_gym_bench_") as tmp:
        cache = Path(tmp)
        env = child_environment(cache, package_root)
        cold = []
        for _ in range(cold_repeats or ctx.repeats(3, 1)):
            empty_directory(cache)
            cold.append(time_process(code, env))
        warm = [time_process(code, env) for _ in range(ctx.repeats(7, 3))]
    return cold, warm


def bench_env_startup(ctx: Context) -> None:
    """gym.make("DiffDriveLine-v1") + reset + step in fresh processes: this tree against
    the baseline revision and the warm floor."""
    report = ctx.report
    cold, warm = cold_and_warm(ctx, ENV_STARTUP_CODE)
    revision = ctx.options.get("baseline_rev") or BASELINE_REVISION
    with tempfile.TemporaryDirectory(prefix="diffdrive-startup-base-") as tmp:
        try:
            base = baseline_tree(revision, Path(tmp) / "baseline")
        except (OSError, subprocess.CalledProcessError) as error:
            base = None
            report.note(f"no baseline revision {revision!r} here ({error})")
        if base is not None:
            base_cold, base_warm = cold_and_warm(ctx, ENV_STARTUP_CODE, base,
                                                 ctx.repeats(2, 1))
    with tempfile.TemporaryDirectory(prefix="diffdrive_gym_floor_") as tmp:
        script = Path(tmp) / "floor.py"  # a file: numba caches functions of files only
        script.write_text(FLOOR_CODE)
        run = f"import runpy; runpy.run_path({str(script)!r})"
        env = child_environment(Path(tmp))
        time_process(run, env)  # compiles and caches
        floor = [time_process(run, env) for _ in range(ctx.repeats(7, 3))]

    def wall(runs: list) -> float:
        return statistics.median(t for t, _ in runs)

    def cpu(runs: list) -> str:
        return f"CPU {statistics.median(o['cpu_s'] for _, o in runs):.2f} s"

    if any(o["sympy_imported"] for _, o in cold + warm):
        raise RuntimeError("the env's start imported sympy: the shipped model source is stale")
    if base is not None and not all(o["package"].startswith(str(base)) for _, o in base_cold):
        raise RuntimeError(f"the baseline runs imported {base_cold[0][1]['package']}")
    report.value("env, cold: empty kernel cache", wall(cold), "s",
                 f"{cpu(cold)}; runs {[round(t, 2) for t, _ in cold]}; no sympy")
    report.value("env, warm: cached kernels", wall(warm), "s", cpu(warm))
    report.value("floor: gymnasium + numba + one cached function", wall(floor), "s", cpu(floor))
    if base is not None:
        report.value(f"env, cold, revision {revision}", wall(base_cold), "s", cpu(base_cold))
        report.value(f"env, warm, revision {revision}", wall(base_warm), "s", cpu(base_warm))
        report.ratio(f"env cold start: revision {revision} / this tree", wall(base_cold),
                     wall(cold), baseline="the same process of the baseline revision")
        report.ratio(f"env warm start: revision {revision} / this tree", wall(base_warm),
                     wall(warm), baseline="the same process of the baseline revision")
    report.ratio("env, cold: 5 s target / cold", 5.0, wall(cold), baseline="target cold < 5 s",
                 target=1.0)
    report.ratio("env, warm: 0.8 s target / warm", 0.8, wall(warm),
                 baseline="target warm < 0.8 s", target=1.0)
    report.ratio("env, warm / floor", wall(warm), wall(floor),
                 baseline="what a warm start costs above gymnasium + numba themselves")
