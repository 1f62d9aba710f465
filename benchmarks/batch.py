"""``batch``: robot-steps per second of the batched compiled core, a robot-step being one
0.05 s control step of ``core.stable_substeps`` RK4 substeps (``rk4_advance``), at N = 1,
16, 256, 1024 robots with their own K1, K2; baselines: the same RK4 with the plain-numpy
evaluator of the same expressions, and the post's method. Target: >= 300k robot-steps/s
at N = 1024."""

from __future__ import annotations

import statistics
from collections.abc import Callable

import numpy as np

from benchmarks.drift import DRIFT_T_FINAL, post_run_seconds
from benchmarks.harness import CONTROL_DT, V_MAX, Context, rate_per_second, section
from diffdrive_gym import RobotParams
from diffdrive_gym.simulation import core
from diffdrive_gym.simulation.layout import N_PARAMETERS, N_STATES, PARAMETER_NAMES

BATCH_SIZES = (1, 16, 256, 1024)


def batch_inputs(n: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """n robots at rest, the post's robot with K1, K2 uniform in [0.95, 1.05] and random
    voltages in [-24, 24] V: states (n, 9), volts (n, 2), params (n, 11)."""
    rng = np.random.default_rng(seed)
    params = np.tile(RobotParams().to_array(), (n, 1))
    k_columns = [PARAMETER_NAMES.index("K1"), PARAMETER_NAMES.index("K2")]
    params[:, k_columns] = rng.uniform(0.95, 1.05, (n, 2))
    volts = rng.uniform(-V_MAX, V_MAX, (n, 2))
    assert params.shape == (n, N_PARAMETERS)
    return np.zeros((n, N_STATES)), np.ascontiguousarray(volts), np.ascontiguousarray(params)


def numpy_rk4_advance(rhs: Callable, states: np.ndarray, volts: np.ndarray,
                      params: np.ndarray, h: float, n_steps: int) -> np.ndarray:
    """Baseline: the same classical RK4 with the plain-numpy evaluator, vectorised over robots."""
    s = states
    for _ in range(n_steps):
        k1 = rhs(s, volts, params)
        k2 = rhs(s + 0.5 * h * k1, volts, params)
        k3 = rhs(s + 0.5 * h * k2, volts, params)
        k4 = rhs(s + h * k3, volts, params)
        s = s + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return s


@section("batch", "batched compiled core: robot-steps/s (one 0.05 s control step each)")
def bench_batch(ctx: Context) -> None:
    from diffdrive_gym.simulation.codegen import numpy_rhs

    report = ctx.report
    hub_force = "wheel"
    kernels = core.batch_kernels(hub_force)
    reference_rhs = numpy_rhs(hub_force)
    budget = 0.1 if ctx.quick else 0.3
    post_rate = (DRIFT_T_FINAL / CONTROL_DT) / post_run_seconds(ctx)
    report.value("post method (odeint drift run)", post_rate, "robot-steps/s",
                 "200 control steps / median odeint run time")
    for n in BATCH_SIZES:
        states, volts, params = batch_inputs(n)
        substeps = core.stable_substeps(params, CONTROL_DT, V_MAX, hub_force)
        h = CONTROL_DT / substeps

        def compiled_step(states=states, volts=volts, params=params, h=h, n_steps=substeps):
            kernels.rk4_advance(states, volts, params, h, n_steps)

        compiled_step()  # compile / load outside the timing
        rates = [rate_per_second(compiled_step, n, budget) for _ in range(ctx.repeats(5, 3))]
        compiled = statistics.median(rates)
        if not np.all(np.isfinite(states)):
            raise RuntimeError(f"the core diverged at N = {n}")

        numpy_state = {"s": np.zeros_like(states)}

        def numpy_step(state=numpy_state, volts=volts, params=params, h=h, n_steps=substeps):
            state["s"] = numpy_rk4_advance(reference_rhs, state["s"], volts, params, h, n_steps)

        reference = statistics.median(
            [rate_per_second(numpy_step, n, budget / 2) for _ in range(ctx.repeats(3, 1))])
        report.value(f"N = {n:4d}: compiled rk4_advance", compiled, "robot-steps/s",
                     f"{substeps} RK4 substeps of {h * 1e3:.2f} ms")
        report.value(f"N = {n:4d}: numpy RK4, same expressions", reference, "robot-steps/s")
        report.ratio(f"N = {n:4d}: compiled / numpy", compiled, reference,
                     baseline="plain-numpy evaluator, vectorised over robots")
        report.ratio(f"N = {n:4d}: compiled / post method", compiled, post_rate,
                     baseline="post's odeint, per simulated 0.05 s")
        if n == BATCH_SIZES[-1]:
            report.ratio(f"N = {n:4d}: compiled / 300k target", compiled, 300_000.0,
                         baseline="target 300,000 robot-steps/s", target=1.0)


