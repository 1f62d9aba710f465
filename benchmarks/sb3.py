"""``sb3``: the SB3 adapter's overhead over the raw vector env (N = 1024); ``memory``: the
N = 1024 vector env's memory in a fresh process."""

from __future__ import annotations

import os
import statistics

import numpy as np

from benchmarks.harness import Context, rate_per_second, section, time_process


@section("sb3", "SB3 adapter overhead over the raw vector env (N = 1024)")
def bench_sb3(ctx: Context) -> None:
    from diffdrive_gym.integrations.sb3 import DiffDriveVecEnv
    from diffdrive_gym.tasks import DiffDriveLineVectorEnv

    report = ctx.report
    budget = 0.3 if ctx.quick else 1.0
    n = 1024
    actions = np.full((n, 2), 0.5, dtype=np.float32)
    raw = DiffDriveLineVectorEnv(n)
    raw.reset(seed=0)
    adapter = DiffDriveVecEnv(n)
    adapter.seed(0)
    adapter.reset()
    raw_rate, adapter_rate = [], []
    for _ in range(ctx.repeats(5, 3)):  # interleaved, so load changes hit both alike
        raw_rate.append(rate_per_second(lambda: raw.step(actions), n, budget))
        adapter_rate.append(rate_per_second(lambda: adapter.step(actions), n, budget))
    raw_median, adapter_median = statistics.median(raw_rate), statistics.median(adapter_rate)
    report.value("DiffDriveLineVectorEnv.step", raw_median, "env-steps/s")
    report.value("DiffDriveVecEnv.step (SB3 VecEnv)", adapter_median, "env-steps/s",
                 "episodes end and restart as in training (400-step limit)")
    overhead = raw_median / adapter_median - 1.0
    report.value("adapter overhead", 100 * overhead, "%")
    report.ratio("1.2 / (adapter cost / raw cost)", 1.2 * adapter_median, raw_median,
                 baseline="target: adapter adds <= 20 %", target=1.0)




MEMORY_CODE = """\
import json, resource, tracemalloc
import numpy as np
from diffdrive_gym.tasks import DiffDriveLineVectorEnv
DiffDriveLineVectorEnv(1).reset(seed=0)  # imports and loads the compiled kernels
before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
tracemalloc.start()
venv = DiffDriveLineVectorEnv(1024)
venv.reset(seed=0)
actions = np.full((1024, 2), 0.5, dtype=np.float32)
for _ in range(450):  # past the 400-step limit: autoresets included
    venv.step(actions)
traced_peak = tracemalloc.get_traced_memory()[1]
after = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
print(json.dumps({"before_kib": before, "after_kib": after, "traced_peak_b": traced_peak}))
"""


@section("memory", "memory of the N = 1024 vector env (fresh process)")
def bench_memory(ctx: Context) -> None:
    report = ctx.report
    _, out = time_process(MEMORY_CODE, dict(os.environ))
    mib = 2**20
    traced = out["traced_peak_b"] / mib
    added_rss = (out["after_kib"] - out["before_kib"]) / 1024
    report.value("process peak RSS before the env", out["before_kib"] / 1024, "MiB",
                 "python + numpy + numba/LLVM + gymnasium + loaded kernels")
    report.value("process peak RSS after N = 1024, 450 steps", out["after_kib"] / 1024, "MiB")
    report.value("peak RSS added by the N = 1024 env", added_rss, "MiB")
    report.value("peak Python/numpy allocations of the env", traced, "MiB", "tracemalloc")
    report.ratio("200 MB / env's peak allocations", 200e6 / mib, max(traced, added_rss),
                 baseline="target: the N = 1024 env uses < 200 MB", target=1.0)


