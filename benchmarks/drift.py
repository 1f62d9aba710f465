"""``drift``: the post's 10 s drift run (K2 = 0.99, 24/24 V, post law) by ``simulate()``
versus the post's own method (its lambdified LagrangesMethod rhs inside ``odeint``,
``diffdrive_zoo/post_method.py``). Target: >= 1000x."""

from __future__ import annotations

import numpy as np

import diffdrive_gym
from benchmarks.harness import CONTROL_DT, V_MAX, Context, median_seconds, section
from diffdrive_gym import RobotParams, simulate
from diffdrive_gym.simulation import core
from diffdrive_zoo import post_method

DRIFT_PARAMS = RobotParams(K2=0.99)
DRIFT_VOLTS = (24.0, 24.0)
DRIFT_T_FINAL = 10.0  # s
POST_SAMPLES = 1000  # the post's linspace(0, 10, 1000)


def post_rhs(ctx: Context) -> post_method.RhsFunction:
    """The post's lambdified rhs (built once per run; the build is timed by ``drift``)."""
    return ctx.shared("post_rhs", post_method.build)


def post_run_seconds(ctx: Context) -> float:
    """Median wall time of the post's odeint drift run (its rhs already built)."""
    rhs_func = post_rhs(ctx)
    return ctx.shared("post_run_seconds", lambda: median_seconds(
        lambda: run_post_drift(rhs_func), ctx.repeats(5, 3)))


def run_post_drift(rhs_func: post_method.RhsFunction) -> np.ndarray:
    """The post's cell 27: K2 = 0.99, 24/24 V, 10 s, odeint at 1000 samples; (1000, 15)."""
    values = post_method.values_from_params(DRIFT_PARAMS)
    return post_method.run(values, DRIFT_VOLTS, DRIFT_T_FINAL, POST_SAMPLES, rhs_func=rhs_func)


def run_simulate_drift(dt: float | None = None) -> diffdrive_gym.Trajectory:
    """The same run by ``simulate()`` (post law, the post's)."""
    return simulate(DRIFT_VOLTS, DRIFT_T_FINAL, params=DRIFT_PARAMS, hub_force="post", dt=dt)


def count_post_evaluations(rhs_func: post_method.RhsFunction) -> int:
    """How many times odeint evaluates the post's rhs in the drift run."""
    calls = [0]

    def counting(*arguments: float) -> np.ndarray:
        calls[0] += 1
        return rhs_func(*arguments)

    run_post_drift(counting)
    return calls[0]


@section("drift", "the post's 10 s drift run: simulate() vs the post's odeint method")
def bench_drift(ctx: Context) -> None:
    report = ctx.report

    def build() -> None:
        ctx.store("post_rhs", post_method.build())

    build_seconds = median_seconds(build, ctx.repeats(3, 1))
    report.value("post: build (LagrangesMethod + rhs + lambdify)", build_seconds, "s",
                 "symbolic, once per process")
    post_seconds = post_run_seconds(ctx)
    report.value("post: odeint run", post_seconds, "s", "LSODA, default tolerances")
    sim_seconds = median_seconds(run_simulate_drift, ctx.repeats(21, 7), warmup=True)
    report.value("simulate(): default dt", sim_seconds, "s")
    substeps = core.stable_substeps(DRIFT_PARAMS.to_array()[None], CONTROL_DT, V_MAX, "post")
    env_dt = CONTROL_DT / substeps
    env_seconds = median_seconds(lambda: run_simulate_drift(env_dt), ctx.repeats(21, 7),
                                 warmup=True)
    report.value("simulate(): dt = 0.05 s / stable substeps", env_seconds, "s",
                 f"dt = {env_dt * 1e3:.3f} ms ({substeps} substeps, as the env)")

    y_post = run_post_drift(post_rhs(ctx))[-1, post_method.POST_STATE_NAMES.index("y")]
    y_sim = run_simulate_drift()["y"][-1]
    y_env = run_simulate_drift(env_dt)["y"][-1]
    report.value("y(10 s) post", float(y_post), "m")
    report.value("y(10 s) simulate() default dt", float(y_sim), "m",
                 f"relative difference to post {abs(y_sim / y_post - 1):.1e}")
    report.value("y(10 s) simulate() env dt", float(y_env), "m",
                 f"relative difference to post {abs(y_env / y_post - 1):.1e}")

    post_evaluations = count_post_evaluations(post_rhs(ctx))
    sim_evaluations = 4 * (len(run_simulate_drift().t) - 1)  # classical RK4: 4 per step
    env_evaluations = 4 * (len(run_simulate_drift(env_dt).t) - 1)
    report.value("post: rhs evaluations (odeint, LSODA)", post_evaluations, "calls")
    report.value("simulate(): rhs evaluations, default dt", sim_evaluations, "calls")
    report.value("simulate(): rhs evaluations, env dt", env_evaluations, "calls")
    report.ratio("per rhs evaluation: post / compiled",
                 post_seconds / post_evaluations, sim_seconds / sim_evaluations,
                 baseline="wall time per evaluation, integrator overhead included")
    report.ratio("speedup: odeint run / simulate()", post_seconds, sim_seconds,
                 baseline="post odeint run vs simulate(), both warm", target=1000)
    report.ratio("speedup: odeint run / simulate(env dt)", post_seconds, env_seconds,
                 baseline="post odeint run vs simulate(dt = env substep)", target=1000)
    report.ratio("speedup: build + run / simulate()", build_seconds + post_seconds, sim_seconds,
                 baseline="post from scratch in a process vs warm simulate()", target=1000)


