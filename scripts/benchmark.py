"""Benchmarks of diffdrive-gym, each figure printed beside a baseline measured in the same run.

Sections (run all, or pick with ``--only NAME``; ``--list`` shows them):

- ``drift``: the post's 10 s drift run (K2 = 0.99, 24/24 V, post law) by ``simulate()``
  versus the post's own method (its lambdified LagrangesMethod rhs inside ``odeint``,
  ``diffdrive_zoo/post_method.py``). Target: >= 1000x.
- ``batch``: robot-steps per second of the batched compiled core, a robot-step being one
  0.05 s control step of ``core.stable_substeps`` RK4 substeps (``rk4_advance``), at
  N = 1, 16, 256, 1024 robots with their own K1, K2; baselines: the same RK4 with the
  plain-numpy evaluator of the same expressions, and the post's method. Target: >= 300k
  robot-steps/s at N = 1024.
- ``export``: the exported C99 and ONNX (``scripts/export.py``): ``diffdrive_rk4`` compiled
  with ``cc -O2`` against the numba core's ``rk4_advance`` (N = 1, robot-steps/s, same run;
  target: within 1.5x), and ``diffdrive_ppo_act`` in C and the ONNX actor (onnxruntime)
  per call against the exported policy's ``PPOAgent.act``.
- ``startup``: wall time of a fresh process running ``import diffdrive_gym; simulate(...)``
  with an empty kernel cache (cold) and a filled one (warm); baselines: a bare interpreter
  and the post's method in a fresh process. Targets: warm < 1 s, cold < 10 s.

Every timing is a median over repeats. Results can be written as JSON (``--json PATH``).
More sections are added with the :func:`section` decorator::

    @section("env", "Gymnasium env steps per second")
    def bench_env(ctx: Context) -> None:
        ctx.report.value("steps_per_s", ..., "1/s")
        ctx.report.ratio("speedup", ..., ..., baseline="...")

Usage::

    python scripts/benchmark.py [--quick] [--only drift --only batch] [--json out.json]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

import diffdrive_gym
from diffdrive_gym import RobotParams, simulate
from diffdrive_gym.simulation import core
from diffdrive_gym.simulation.layout import N_PARAMETERS, N_STATES, PARAMETER_NAMES
from diffdrive_zoo import post_method

SCRIPTS = Path(__file__).resolve().parent

CONTROL_DT = 0.05
"""s, one control step (the env's), the unit of a robot-step."""
V_MAX = 24.0
"""V, the largest voltage (the env's V_max): sets the probe speeds of stable_substeps."""
DRIFT_PARAMS = RobotParams(K2=0.99)
DRIFT_VOLTS = (24.0, 24.0)
DRIFT_T_FINAL = 10.0  # s
POST_SAMPLES = 1000  # the post's linspace(0, 10, 1000)
BATCH_SIZES = (1, 16, 256, 1024)


# --------------------------------------------------------------------------- reporting


class Report:
    """Prints results as they come and keeps them for the JSON file."""

    def __init__(self) -> None:
        self.sections: dict[str, dict[str, Any]] = {}
        self._current: dict[str, Any] = {}

    def begin(self, name: str, title: str) -> None:
        """Start a section: later values and ratios belong to it."""
        self._current = self.sections.setdefault(name, {"title": title})
        print(f"\n== {name}: {title}")

    def value(self, key: str, value: float, unit: str, note: str = "") -> None:
        """A measured figure (a median unless the note says otherwise)."""
        self._current[key] = {"value": value, "unit": unit, **({"note": note} if note else {})}
        print(f"  {key:<44} {_format(value, unit):>14}" + (f"   {note}" if note else ""))

    def ratio(self, key: str, numerator: float, denominator: float, *, baseline: str,
              target: float | None = None) -> float:
        """numerator / denominator, printed as "123x", with what it compares and the target."""
        ratio = numerator / denominator
        entry: dict[str, Any] = {"ratio": ratio, "baseline": baseline}
        line = f"  {key:<44} {ratio:>13.1f}x   ({baseline})"
        if target is not None:
            entry["target"] = target
            entry["target_met"] = bool(ratio >= target)
            line += f"   target >= {target:g}x: {'met' if ratio >= target else 'NOT MET'}"
        self._current[key] = entry
        print(line)
        return ratio

    def note(self, text: str) -> None:
        """A line of context (printed, not stored)."""
        print(f"  {text}")


def _format(value: float, unit: str) -> str:
    if unit == "s":
        if value < 1e-3:
            return f"{value * 1e6:.1f} us"
        if value < 1.0:
            return f"{value * 1e3:.2f} ms"
        return f"{value:.2f} s"
    if unit == "m":
        return f"{value:.6g} {unit}"
    if abs(value) >= 1e4:
        return f"{value:,.0f} {unit}"
    return f"{value:.4g} {unit}"


# --------------------------------------------------------------------------- harness


@dataclasses.dataclass
class Context:
    """What a section needs: the report, the repeat policy, and baselines shared by sections.

    Attributes:
        report: where results go.
        quick: fewer repeats and shorter runs (a smoke run, noisier numbers).
    """

    report: Report
    quick: bool = False
    _shared: dict[str, Any] = dataclasses.field(default_factory=dict)

    def repeats(self, full: int, quick: int) -> int:
        """How many timed repeats a measurement gets."""
        return quick if self.quick else full

    def shared(self, key: str, compute: Callable[[], Any]) -> Any:
        """A baseline computed once per run and reused by every section that needs it."""
        if key not in self._shared:
            self._shared[key] = compute()
        return self._shared[key]

    def store(self, key: str, value: Any) -> None:
        """Set a shared baseline (e.g. one a section has just measured)."""
        self._shared[key] = value

    def post_rhs(self) -> post_method.RhsFunction:
        """The post's lambdified rhs (built once; the build is timed by ``drift``)."""
        return self.shared("post_rhs", post_method.build)

    def post_run_seconds(self) -> float:
        """Median wall time of the post's odeint drift run (its rhs already built)."""
        rhs_func = self.post_rhs()
        return self.shared("post_run_seconds", lambda: median_seconds(
            lambda: run_post_drift(rhs_func), self.repeats(5, 3)))


@dataclasses.dataclass(frozen=True)
class Section:
    """A named benchmark: ``function(ctx)`` reports through ``ctx.report``."""

    name: str
    title: str
    function: Callable[[Context], None]


SECTIONS: dict[str, Section] = {}


def section(name: str, title: str) -> Callable[[Callable[[Context], None]], Callable]:
    """Register a benchmark section under ``name`` (run in registration order)."""

    def register(function: Callable[[Context], None]) -> Callable[[Context], None]:
        if name in SECTIONS:
            raise ValueError(f"benchmark section {name!r} is already registered")
        SECTIONS[name] = Section(name, title, function)
        return function

    return register


def median_seconds(function: Callable[[], object], repeats: int, warmup: bool = False) -> float:
    """Median wall time of ``repeats`` calls of ``function`` (s), after an untimed call if asked."""
    if warmup:
        function()
    samples = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        samples.append(time.perf_counter() - start)
    return statistics.median(samples)


def rate_per_second(step: Callable[[], object], work_per_step: float, budget: float) -> float:
    """work_per_step * calls / elapsed, calling ``step`` until ``budget`` s have passed."""
    calls = 0
    start = time.perf_counter()
    while True:
        step()
        calls += 1
        elapsed = time.perf_counter() - start
        if elapsed >= budget and calls >= 2:
            return work_per_step * calls / elapsed


# --------------------------------------------------------------------------- drift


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
    post_seconds = ctx.post_run_seconds()
    report.value("post: odeint run", post_seconds, "s", "LSODA, default tolerances")
    sim_seconds = median_seconds(run_simulate_drift, ctx.repeats(21, 7), warmup=True)
    report.value("simulate(): default dt", sim_seconds, "s")
    substeps = core.stable_substeps(DRIFT_PARAMS.to_array()[None], CONTROL_DT, V_MAX, "post")
    env_dt = CONTROL_DT / substeps
    env_seconds = median_seconds(lambda: run_simulate_drift(env_dt), ctx.repeats(21, 7),
                                 warmup=True)
    report.value("simulate(): dt = 0.05 s / stable substeps", env_seconds, "s",
                 f"dt = {env_dt * 1e3:.3f} ms ({substeps} substeps, as the env)")

    y_post = run_post_drift(ctx.post_rhs())[-1, post_method.POST_STATE_NAMES.index("y")]
    y_sim = run_simulate_drift()["y"][-1]
    y_env = run_simulate_drift(env_dt)["y"][-1]
    report.value("y(10 s) post", float(y_post), "m")
    report.value("y(10 s) simulate() default dt", float(y_sim), "m",
                 f"relative difference to post {abs(y_sim / y_post - 1):.1e}")
    report.value("y(10 s) simulate() env dt", float(y_env), "m",
                 f"relative difference to post {abs(y_env / y_post - 1):.1e}")

    post_evaluations = count_post_evaluations(ctx.post_rhs())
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


# --------------------------------------------------------------------------- batch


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
    post_rate = (DRIFT_T_FINAL / CONTROL_DT) / ctx.post_run_seconds()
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


# --------------------------------------------------------------------------- startup

STARTUP_CODE = """\
import json, sys, time
start = time.perf_counter()
import diffdrive_gym
from diffdrive_gym import RobotParams
traj = diffdrive_gym.simulate((24.0, 24.0), 10.0, params=RobotParams(K2=0.99), hub_force="post")
print(json.dumps({"y": float(traj["y"][-1]), "sympy_imported": "sympy" in sys.modules,
                  "in_process_s": time.perf_counter() - start}))
"""

POST_STARTUP_CODE = """\
import json, sys
from diffdrive_zoo import post_method
xs = post_method.run(post_method.POST_VALUES_K2_099, (24.0, 24.0), 10.0, 1000)
print(json.dumps({{"y": float(xs[-1, 1])}}))
"""


def child_environment(cache: Path) -> dict[str, str]:
    """The benchmark's environment with the kernel cache at ``cache`` and this package first
    on the path; numba's own cache goes beside the kernels (NUMBA_CACHE_DIR removed)."""
    env = dict(os.environ)
    env["DIFFDRIVE_GYM_CACHE_DIR"] = str(cache)
    env.pop("NUMBA_CACHE_DIR", None)
    package_root = str(Path(diffdrive_gym.__file__).resolve().parent.parent)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (package_root, env.get("PYTHONPATH")) if p)
    return env


def time_process(code: str, env: dict[str, str]) -> tuple[float, dict]:
    """Wall time (s) of ``python -c code`` in a fresh process, and its JSON output (if any)."""
    start = time.perf_counter()
    done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                          timeout=300)
    elapsed = time.perf_counter() - start
    if done.returncode != 0:
        raise RuntimeError(f"child process failed:\n{done.stderr}")
    lines = done.stdout.strip().splitlines()
    return elapsed, (json.loads(lines[-1]) if lines else {})


def empty_directory(path: Path) -> None:
    """Remove everything in ``path`` (kept itself)."""
    for child in path.iterdir():
        if child.is_dir():
            shutil.rmtree(child)
        else:
            child.unlink()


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
                     f"derive + generate + numba compile; runs {[round(t, 2) for t in cold_times]}")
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
            time_process(POST_STARTUP_CODE.format(scripts=str(SCRIPTS)), env)[0]
            for _ in range(ctx.repeats(3, 1)))
        report.value("post's method in a fresh process", post, "s", "import sympy, build, odeint")
    report.ratio("warm: 1 s target / warm", 1.0, warm, baseline="target warm < 1 s", target=1.0)
    report.ratio("cold: 10 s target / cold", 10.0, cold, baseline="target cold < 10 s",
                 target=1.0)
    report.ratio("cold / warm", cold, warm, baseline="what the disk cache saves")
    report.ratio("post fresh process / warm", post, warm,
                 baseline="the post's method end to end vs warm diffdrive_gym")
    report.ratio("warm / bare interpreter", warm, bare, baseline="python -c pass")


# --------------------------------------------------------------------------- env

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
    rates: dict[str, list[float]] = {env_id: [] for env_id in ids}
    for _ in range(ctx.repeats(3, 2)):  # interleaved, so load changes hit all alike
        for env_id, venv in envs.items():
            start = time.perf_counter()
            for _ in range(episode):
                venv.step(actions)
            rates[env_id].append(n * episode / (time.perf_counter() - start))
    medians = {env_id: statistics.median(values) for env_id, values in rates.items()}
    for env_id, venv in envs.items():
        report.value(f"{env_id}, N = 1024", medians[env_id], "env-steps/s",
                     f"{venv.unwrapped.batch.n_substeps} RK4 substeps")
    line, path, realism = (medians[env_id] for env_id in ids)
    report.ratio("1.3 / (path cost / line cost)", 1.3 * path, line,
                 baseline="target: the path task within 1.3x of the line task", target=1.0)
    rng = np.random.default_rng(0)
    for env_id in ids[:2]:
        batch = envs[env_id].unwrapped.batch
        reset = median_seconds(lambda b=batch: b.reset_row(0, rng, {}), ctx.repeats(50, 20))
        report.value(f"{env_id}: one episode reset", reset * 1e6, "us",
                     "the path task draws and packs a random path")
    report.ratio("1.2 / (randomized cost / plain cost)", 1.2 * realism, line,
                 baseline="target: noise, delay, parameter ranges within 1.2x", target=1.0)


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


# --------------------------------------------------------------------------- agents


@section("agents", "controllers: time per act(obs) against one env step")
def bench_agents(ctx: Context) -> None:
    import gymnasium as gym

    from agents import AGENT_NAMES, make_agent

    report = ctx.report
    env = gym.make(diffdrive_gym.ENV_ID).unwrapped
    obs, _ = env.reset(seed=0)
    action = np.array([0.5, 0.5], dtype=np.float32)
    step = median_seconds(lambda: env.step(action), ctx.repeats(2001, 501), warmup=True)
    report.value("env.step (single env)", step, "s")
    for name in AGENT_NAMES:
        agent = make_agent(name)
        agent.reset()
        act = median_seconds(lambda agent=agent: agent.act(obs), ctx.repeats(2001, 501),
                             warmup=True)
        report.value(f"{name}.act", act, "s")
        report.ratio(f"{name}: 1 ms / act", 1e-3, act, baseline="target: act < 1 ms",
                     target=1.0 if name == "ppo" else None)


# --------------------------------------------------------------------------- export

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


# --------------------------------------------------------------------------- main


def machine_info() -> dict[str, Any]:
    """Where the numbers were measured."""
    import numba
    import scipy
    import sympy

    return {
        "python": platform.python_version(),
        "platform": platform.platform(),
        "cpu_count": os.cpu_count(),
        "load_average_1min_at_start": os.getloadavg()[0],  # other jobs share the machine
        "numpy": np.__version__,
        "numba": numba.__version__,
        "scipy": scipy.__version__,
        "sympy": sympy.__version__,
        "diffdrive_gym": diffdrive_gym.__version__,
    }


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--only", action="append", metavar="NAME",
                        help="run only this section (repeatable, or comma-separated)")
    parser.add_argument("--quick", action="store_true", help="fewer repeats (a smoke run)")
    parser.add_argument("--json", type=Path, metavar="PATH", help="also write results as JSON")
    parser.add_argument("--list", action="store_true", help="list the sections and exit")
    return parser.parse_args(argv)


def selected_sections(only: list[str] | None) -> list[Section]:
    """The sections to run, in registration order; ValueError for unknown names."""
    if not only:
        return list(SECTIONS.values())
    names = [name.strip() for entry in only for name in entry.split(",") if name.strip()]
    unknown = [name for name in names if name not in SECTIONS]
    if unknown:
        raise ValueError(f"--only: unknown section(s) {unknown}; allowed: {list(SECTIONS)}")
    return [SECTIONS[name] for name in SECTIONS if name in names]


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    if args.list:
        for entry in SECTIONS.values():
            print(f"{entry.name:<10} {entry.title}")
        return 0
    try:
        sections = selected_sections(args.only)
    except ValueError as error:
        print(error, file=sys.stderr)
        return 2
    info = machine_info()
    print("diffdrive-gym benchmark ({}); ".format("quick" if args.quick else "full")
          + ", ".join(f"{k} {v}" for k, v in info.items()))
    ctx = Context(report=Report(), quick=args.quick)
    start = time.perf_counter()
    for entry in sections:
        ctx.report.begin(entry.name, entry.title)
        section_start = time.perf_counter()
        entry.function(ctx)
        elapsed = time.perf_counter() - section_start
        load = os.getloadavg()[0]
        ctx.report.sections[entry.name].update(section_seconds=elapsed, load_average_1min=load)
        print(f"  ({entry.name}: {elapsed:.1f} s; 1-min load average {load:.2f} on "
              f"{os.cpu_count()} cores: other jobs inflate the timings)")
    total = time.perf_counter() - start
    print(f"\ntotal benchmark time {total:.1f} s")
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(
            {"machine": info, "quick": args.quick, "total_seconds": total,
             "sections": ctx.report.sections}, indent=2))
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
