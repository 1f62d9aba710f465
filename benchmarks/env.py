"""``env`` and ``vector``: the single env's steps per second against Gymnasium's
Pendulum-v1, and the vector env's env-steps per second against Pendulum-v1,
CartPoleVectorEnv and the bare core."""

from __future__ import annotations

import statistics

import numpy as np

from benchmarks.harness import Context, rate_per_second, section
from diffdrive_gym.simulation import core

ENV_SIZES = (1, 16, 256, 1024)


def pendulum_rate(ctx: Context, budget: float) -> float:
    """Gymnasium's Pendulum-v1, unwrapped, fixed action: steps/s (the per-step baseline)."""
    import gymnasium as gym

    def measure() -> float:
        env = gym.make("Pendulum-v1").unwrapped
        env.reset(seed=0)
        action = np.array([0.5], dtype=np.float32)
        return statistics.median(
            rate_per_second(lambda: env.step(action), 1, budget) for _ in range(ctx.repeats(5, 3)))

    return ctx.shared("pendulum_rate", measure)


@section("env", "single env: DiffDriveLine-v0 steps/s vs Gymnasium's Pendulum-v1")
def bench_env(ctx: Context) -> None:
    from diffdrive_gym.tasks import DiffDriveLineEnv

    report = ctx.report
    budget = 0.2 if ctx.quick else 0.5
    env = DiffDriveLineEnv()
    env.reset(seed=0)
    action = np.array([0.5, 0.5], dtype=np.float32)
    ours = statistics.median(
        rate_per_second(lambda: env.step(action), 1, budget) for _ in range(ctx.repeats(5, 3)))
    pendulum = pendulum_rate(ctx, budget)
    report.value("Pendulum-v1 (unwrapped)", pendulum, "steps/s")
    report.value("DiffDriveLine-v0 (unwrapped)", ours, "steps/s",
                 f"{env.batch.n_substeps} RK4 substeps per step")
    report.ratio("single env / Pendulum-v1", ours, pendulum,
                 baseline="both unwrapped, fixed action", target=1.5)


@section("vector", "vector env: env-steps/s vs Pendulum-v1, CartPoleVectorEnv and the bare core")
def bench_vector(ctx: Context) -> None:
    from gymnasium.envs.classic_control.cartpole import CartPoleVectorEnv

    from diffdrive_gym.tasks import DiffDriveLineVectorEnv

    report = ctx.report
    budget = 0.2 if ctx.quick else 0.5
    pendulum = pendulum_rate(ctx, budget)
    report.value("Pendulum-v1 (unwrapped, single)", pendulum, "steps/s")
    for n in ENV_SIZES:
        venv = DiffDriveLineVectorEnv(n)
        venv.reset(seed=0)
        actions = np.full((n, 2), 0.5, dtype=np.float32)
        ours = statistics.median(rate_per_second(lambda venv=venv, a=actions: venv.step(a), n,
                                                 budget) for _ in range(ctx.repeats(5, 3)))
        cartpole = CartPoleVectorEnv(num_envs=n)
        cartpole.reset(seed=0)
        pushes = np.ones(n, dtype=np.int64)
        cart = statistics.median(rate_per_second(lambda c=cartpole, a=pushes: c.step(a), n,
                                                 budget) for _ in range(ctx.repeats(5, 3)))
        batch = venv.batch
        kernels = core.batch_kernels(batch.hub_force)
        states, volts = batch.states.copy(), np.full((n, 2), 12.0)
        h = batch.task.control_dt / batch.n_substeps

        def bare_step(s=states, v=volts, p=batch.params, h=h, k=batch.n_substeps,
                      advance=kernels.rk4_advance):
            advance(s, v, p, h, k)

        bare = statistics.median(rate_per_second(bare_step, n, budget)
                                 for _ in range(ctx.repeats(5, 3)))
        report.value(f"N = {n:4d}: DiffDriveLineVectorEnv", ours, "env-steps/s")
        report.value(f"N = {n:4d}: CartPoleVectorEnv", cart, "env-steps/s")
        report.value(f"N = {n:4d}: bare core rk4_advance", bare, "robot-steps/s",
                     f"same robots, {batch.n_substeps} substeps")
        report.ratio(f"N = {n:4d}: vector env / Pendulum-v1", ours, pendulum,
                     baseline="env-steps/s vs single Pendulum steps/s",
                     target=10.0 if n == ENV_SIZES[-1] else None)
        report.ratio(f"N = {n:4d}: vector env / CartPoleVectorEnv", ours, cart,
                     baseline="Gymnasium's own batched env (far simpler physics)")
        report.ratio(f"N = {n:4d}: cost per robot-step, env / bare core", bare, ours,
                     baseline="1.0 = no env overhead; target within 1.3x",
                     target=None)
        if n == ENV_SIZES[-1]:
            report.ratio("N = 1024: 1.3 / (env cost / core cost)", 1.3 * ours, bare,
                         baseline="target: env within 1.3x of the bare core", target=1.0)


