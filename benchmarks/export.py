"""``export``: the exported C99 and ONNX (``scripts/export.py``): ``diffdrive_rk4`` compiled
with ``cc -O2`` against the numba core's ``rk4_advance`` (N = 1, robot-steps/s, same
run; target: within 1.5x), and ``diffdrive_ppo_act`` in C and the ONNX actor
(onnxruntime) per call against the exported policy's ``PPOAgent.act``."""

from __future__ import annotations

import shutil
import statistics
import subprocess
import tempfile
from pathlib import Path

import numpy as np

from benchmarks.batch import batch_inputs
from benchmarks.harness import CONTROL_DT, V_MAX, Context, median_seconds, rate_per_second, section
from diffdrive_gym.simulation import core

EXPORT_SHIM = """\
#define DIFFDRIVE_API
#include "diffdrive_model.h"
#include "diffdrive_controllers.h"
void bench_ppo_batch(const float *obs, int n, float *actions)
{
    int j;
    for (j = 0; j < n; ++j) diffdrive_ppo_act(obs + DIFFDRIVE_PPO_N_OBS * j, actions + 2 * j);
}
"""
EXPORT_CONTROL_STEPS = 2000
"""Control steps per timed C / numba call (amortises the ctypes and dispatch overhead)."""


def build_export_library(directory: Path):
    """Export (wheel law, shipped policy) into ``directory`` and compile the headers into a
    shared library with ``cc -std=c99 -O2``; the loaded ctypes library."""
    import ctypes

    from agents.export import export

    cc = shutil.which("cc")
    if cc is None:
        raise RuntimeError("the export section needs a C compiler (`cc`)")
    export(directory)
    (directory / "bench.c").write_text(EXPORT_SHIM)
    subprocess.run([cc, "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-fPIC", "-shared",
                    "bench.c", "-o", "libbench.so", "-lm"], cwd=directory, check=True)
    lib = ctypes.CDLL(str(directory / "libbench.so"))
    f64 = np.ctypeslib.ndpointer(dtype=np.float64, flags="C_CONTIGUOUS")
    f32 = np.ctypeslib.ndpointer(dtype=np.float32, flags="C_CONTIGUOUS")
    lib.diffdrive_rk4.argtypes = [f64, f64, f64, ctypes.c_double, ctypes.c_int]
    lib.bench_ppo_batch.argtypes = [f32, ctypes.c_int, f32]
    lib.diffdrive_ppo_act.argtypes = [f32, f32]
    return lib


@section("export", "exported C99 and ONNX: C RK4 vs the numba core, C and ONNX PPO vs act()")
def bench_export(ctx: Context) -> None:
    import gymnasium as gym
    import onnxruntime as ort
    import torch

    from agents import make_agent
    from agents.export.onnx_policy import input_feed
    from agents.export.policy_weights import load_policy_weights
    from agents.ppo import SHIPPED_ENV_ID, shipped_policy_files

    torch.set_num_threads(1)
    report = ctx.report
    budget = 0.2 if ctx.quick else 0.5
    with tempfile.TemporaryDirectory(prefix="diffdrive-export-") as tmp:
        directory = Path(tmp)
        lib = build_export_library(directory)
        states, volts, params = batch_inputs(1)
        substeps = core.stable_substeps(params, CONTROL_DT, V_MAX, "wheel")
        h = CONTROL_DT / substeps
        kernels = core.batch_kernels("wheel")
        numba_state, c_state = states.copy(), states[0].copy()
        n_steps = substeps * EXPORT_CONTROL_STEPS
        c_volts, c_params = volts[0].copy(), params[0].copy()

        def numba_run() -> None:
            kernels.rk4_advance(numba_state, volts, params, h, n_steps)

        def c_run() -> None:
            lib.diffdrive_rk4(c_state, c_volts, c_params, h, n_steps)

        numba_run()
        c_run()
        numba_rates, c_rates = [], []
        for _ in range(ctx.repeats(7, 3)):  # interleaved, so load changes hit both alike
            numba_rates.append(rate_per_second(numba_run, EXPORT_CONTROL_STEPS, budget))
            c_rates.append(rate_per_second(c_run, EXPORT_CONTROL_STEPS, budget))
        if not (np.all(np.isfinite(numba_state)) and np.all(np.isfinite(c_state))):
            raise RuntimeError("the RK4 runs diverged")
        numba_rate, c_rate = statistics.median(numba_rates), statistics.median(c_rates)
        report.value("numba core rk4_advance, N = 1", numba_rate, "robot-steps/s",
                     f"{substeps} RK4 substeps of {h * 1e3:.2f} ms")
        report.value("C diffdrive_rk4 (cc -O2, via ctypes)", c_rate, "robot-steps/s",
                     f"{EXPORT_CONTROL_STEPS} control steps per call")
        report.ratio("C / numba speed", c_rate, numba_rate, baseline="1.0 = as fast")
        report.ratio("1.5 / (C cost / numba cost)", 1.5 * c_rate, numba_rate,
                     baseline="target: C RK4 within 1.5x of the numba core", target=1.0)

        env = gym.make(SHIPPED_ENV_ID)
        agent = make_agent("ppo", env=env)  # the policy export.py exported
        obs, _ = env.reset(seed=0)
        agent.reset()
        rows = []  # the network's inputs: observation [, LQR command] [, command history]
        for _ in range(400):
            action = agent.act(obs)
            rows.append(agent.last_input)
            obs, _, terminated, truncated, _ = env.step(action)
            if terminated or truncated:
                obs, _ = env.reset()
                agent.reset()
        observations = np.ascontiguousarray(np.tile(np.array(rows), (25, 1)), dtype=np.float32)
        one = np.ascontiguousarray(observations[0])
        one_obs = np.ascontiguousarray(obs)
        actions = np.empty((len(observations), 2), dtype=np.float32)
        repeats = ctx.repeats(2001, 501)
        python_act = median_seconds(lambda: agent.act(one_obs), repeats, warmup=True)
        c_batch = median_seconds(
            lambda: lib.bench_ppo_batch(observations, len(observations), actions),
            ctx.repeats(21, 5), warmup=True) / len(observations)
        single = np.empty(2, dtype=np.float32)
        c_ctypes = median_seconds(lambda: lib.diffdrive_ppo_act(one, single), repeats,
                                  warmup=True)
        options = ort.SessionOptions()
        options.intra_op_num_threads = options.inter_op_num_threads = 1
        session = ort.InferenceSession(str(directory / "ppo_policy.onnx"), options,
                                       providers=["CPUExecutionProvider"])
        weights = load_policy_weights(*shipped_policy_files(SHIPPED_ENV_ID))
        feed, batch_feed = input_feed(weights, one[None]), input_feed(weights, observations)
        onnx_single = median_seconds(lambda: session.run(["action"], feed), repeats,
                                     warmup=True)
        onnx_batch = median_seconds(lambda: session.run(["action"], batch_feed),
                                    ctx.repeats(21, 5), warmup=True) / len(observations)
    report.value("PPOAgent.act, the exported policy", python_act, "s", "torch, one observation")
    report.value("C diffdrive_ppo_act", c_batch, "s", "per call, 10,000 calls in C")
    report.value("C diffdrive_ppo_act via ctypes", c_ctypes, "s", "one call from Python")
    report.value("ONNX actor (onnxruntime), batch 1", onnx_single, "s", "session.run, 1 thread")
    report.value("ONNX actor (onnxruntime), batch 10,000", onnx_batch, "s", "per observation")
    report.ratio("C diffdrive_ppo_act / act speed", python_act, c_batch,
                 baseline='time of PPOAgent.act / C time')
    report.ratio("ONNX batch 1 / act speed", python_act, onnx_single,
                 baseline='time of PPOAgent.act / onnxruntime time')


