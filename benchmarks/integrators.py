"""``integrators``: fewer RK4 substeps for the motor's electrical pole? Two schemes that
take the current's linear -R/L i term (about -500 1/s) exactly, against classical RK4
(the core's ``rk4_step``), each as the accuracy of the position against ``solve_ivp``
(DOP853, rtol = atol = 1e-12) by substeps per 0.05 s, on the post's drift run (post law)
and two "wheel"-law runs:

- Lawson (integrating-factor) RK4: RK4 on w = exp(R/L t) i;
- ETDRK4 (Cox and Matthews 2002): exponential RK4 with the phi functions of -R/L on the
  currents, classical RK4 on the other states (the two agree when R/L -> 0).

Both stay stable with fewer substeps than classical RK4 (6 and 3 against 12 for the
"wheel" law: the stiff pole is exact; what is left, the electromechanical coupling, sits
near +-211j 1/s), but neither is accurate: the fidelity bound of the tests is 1e-6 m of
``solve_ivp``, which classical RK4 meets from 12 substeps on (17 are used, 3e-8 m), and
Lawson and ETDRK4 at no count up to 34 (at 17: 2.6e-2 and 2.2e-5 m on the post's run;
at 34: 2.2e-3 and 2.0e-6 m). The exponential of the current's pole is exact, but the
forcing it multiplies, (V - K phi') / L, varies on the mechanical time scale that the
substeps must still resolve, and both schemes lose order there (stiff order
reduction). So the core keeps classical RK4: the figures here are the measurement behind
that decision (issue 22, item 4).
"""

from __future__ import annotations

import math

import numpy as np

from benchmarks.harness import CONTROL_DT, Context, median_seconds, section
from diffdrive_gym import RobotParams
from diffdrive_gym.simulation.codegen import kernel, load_kernels, numpy_rhs
from diffdrive_gym.simulation.core import rk4_step
from diffdrive_gym.simulation.generated import N_CONSTANTS, constants, rhs
from diffdrive_gym.simulation.layout import N_STATES, P_L, P_R_COIL, S_I1, S_I2

SUBSTEPS = (2, 3, 4, 6, 8, 12, 17, 34)
FIDELITY = 1e-6  # m, the tests' bound against solve_ivp
CASES = (  # hub force, robot, volts, seconds
    ("post", RobotParams(K2=0.99), (24.0, 24.0), 10.0),
    ("wheel", RobotParams(K2=0.99), (24.0, 24.0), 10.0),
    ("wheel", RobotParams(K2=0.9), (24.0, -12.0), 5.0),
)
SCHEMES = ("classical RK4", "Lawson RK4", "ETDRK4")


@kernel()
def lawson_step(s, v, c, h, lam, k1, k2, k3, k4, tmp):
    """Lawson RK4 of h s: x' = -lam x + N(x) on the currents, N = f + lam x (exact for the
    linear part), classical RK4 on the other states."""
    e1 = math.exp(-0.5 * h * lam)
    e2 = e1 * e1
    rhs(s, v, c, k1)
    k1[S_I1] += lam * s[S_I1]
    k1[S_I2] += lam * s[S_I2]
    for m in range(N_STATES):
        tmp[m] = s[m] + 0.5 * h * k1[m]
    tmp[S_I1] *= e1
    tmp[S_I2] *= e1
    rhs(tmp, v, c, k2)
    k2[S_I1] += lam * tmp[S_I1]
    k2[S_I2] += lam * tmp[S_I2]
    for m in range(N_STATES):
        tmp[m] = s[m] + 0.5 * h * k2[m]
    tmp[S_I1] = e1 * s[S_I1] + 0.5 * h * k2[S_I1]
    tmp[S_I2] = e1 * s[S_I2] + 0.5 * h * k2[S_I2]
    rhs(tmp, v, c, k3)
    k3[S_I1] += lam * tmp[S_I1]
    k3[S_I2] += lam * tmp[S_I2]
    for m in range(N_STATES):
        tmp[m] = s[m] + h * k3[m]
    tmp[S_I1] = e2 * s[S_I1] + h * e1 * k3[S_I1]
    tmp[S_I2] = e2 * s[S_I2] + h * e1 * k3[S_I2]
    rhs(tmp, v, c, k4)
    k4[S_I1] += lam * tmp[S_I1]
    k4[S_I2] += lam * tmp[S_I2]
    for m in range(N_STATES):
        if m == S_I1 or m == S_I2:
            s[m] = e2 * s[m] + h / 6.0 * (e2 * k1[m] + 2.0 * e1 * (k2[m] + k3[m]) + k4[m])
        else:
            s[m] += h / 6.0 * (k1[m] + 2.0 * k2[m] + 2.0 * k3[m] + k4[m])


@kernel()
def etd_step(s, v, c, h, lam, k1, k2, k3, k4, a, b, u):
    """ETDRK4 (Cox-Matthews) of h s on the currents (linear part -lam), classical RK4 on
    the other states; a, b, u: scratch stage states."""
    z = -lam * h
    e = math.exp(z)
    e_half = math.exp(0.5 * z)
    q = h * (e_half - 1.0) / z
    f1 = h * (-4.0 - z + e * (4.0 - 3.0 * z + z * z)) / (z * z * z)
    f2 = h * (2.0 + z + e * (-2.0 + z)) / (z * z * z)
    f3 = h * (-4.0 - 3.0 * z - z * z + e * (4.0 - z)) / (z * z * z)
    rhs(s, v, c, k1)
    k1[S_I1] += lam * s[S_I1]
    k1[S_I2] += lam * s[S_I2]
    for m in range(N_STATES):
        a[m] = s[m] + 0.5 * h * k1[m]
    a[S_I1] = e_half * s[S_I1] + q * k1[S_I1]
    a[S_I2] = e_half * s[S_I2] + q * k1[S_I2]
    rhs(a, v, c, k2)
    k2[S_I1] += lam * a[S_I1]
    k2[S_I2] += lam * a[S_I2]
    for m in range(N_STATES):
        b[m] = s[m] + 0.5 * h * k2[m]
    b[S_I1] = e_half * s[S_I1] + q * k2[S_I1]
    b[S_I2] = e_half * s[S_I2] + q * k2[S_I2]
    rhs(b, v, c, k3)
    k3[S_I1] += lam * b[S_I1]
    k3[S_I2] += lam * b[S_I2]
    for m in range(N_STATES):
        u[m] = s[m] + h * k3[m]
    u[S_I1] = e_half * a[S_I1] + q * (2.0 * k3[S_I1] - k1[S_I1])
    u[S_I2] = e_half * a[S_I2] + q * (2.0 * k3[S_I2] - k1[S_I2])
    rhs(u, v, c, k4)
    k4[S_I1] += lam * u[S_I1]
    k4[S_I2] += lam * u[S_I2]
    for m in range(N_STATES):
        if m == S_I1 or m == S_I2:
            s[m] = e * s[m] + f1 * k1[m] + 2.0 * f2 * (k2[m] + k3[m]) + f3 * k4[m]
        else:
            s[m] += h / 6.0 * (k1[m] + 2.0 * k2[m] + 2.0 * k3[m] + k4[m])


@kernel("void(float64[:, ::1], float64[:, ::1], float64[::1], float64, int64, int64)")
def scheme_trajectory(states, volts, params, h, n_sub, scheme):
    """states[1:] from states[0]: n_sub steps of h s of ``scheme`` (0 classical RK4, 1
    Lawson, 2 ETDRK4) per sample, volts[k] held over them."""
    scratch = np.empty((8, N_STATES))
    c = np.empty(N_CONSTANTS)
    constants(params, c)
    lam = params[P_R_COIL] / params[P_L]
    for k in range(volts.shape[0]):
        states[k + 1] = states[k]
        s = states[k + 1]
        for _ in range(n_sub):
            if scheme == 0:
                rk4_step(s, volts[k], c, h, scratch[0], scratch[1], scratch[2], scratch[3],
                         scratch[4])
            elif scheme == 1:
                lawson_step(s, volts[k], c, h, lam, scratch[0], scratch[1], scratch[2],
                            scratch[3], scratch[4])
            else:
                etd_step(s, volts[k], c, h, lam, scratch[0], scratch[1], scratch[2],
                         scratch[3], scratch[5], scratch[6], scratch[7])


def trajectory(hub_force: str, params: RobotParams, volts: tuple, seconds: float,
               n_sub: int, scheme: int) -> np.ndarray:
    """(T / 0.05 + 1, 9) states every control step from rest."""
    module = load_kernels(hub_force, [rk4_step, lawson_step, etd_step, scheme_trajectory])
    n = round(seconds / CONTROL_DT)
    states = np.zeros((n + 1, N_STATES))
    module.scheme_trajectory(states, np.tile(np.asarray(volts, dtype=np.float64), (n, 1)),
                             params.to_array(), CONTROL_DT / n_sub, n_sub, scheme)
    return states


def reference(hub_force: str, params: RobotParams, volts: tuple, seconds: float) -> np.ndarray:
    """The same samples by scipy's DOP853 at rtol = atol = 1e-12 on the plain-numpy rhs."""
    from scipy.integrate import solve_ivp

    f, p, v = numpy_rhs(hub_force), params.to_array()[None], np.asarray(volts)[None]
    n = round(seconds / CONTROL_DT)
    solution = solve_ivp(lambda t, x: f(x[None], v, p)[0], (0.0, seconds), np.zeros(N_STATES),
                         method="DOP853", rtol=1e-12, atol=1e-12,
                         t_eval=np.linspace(0.0, seconds, n + 1))
    return solution.y.T


@section("integrators", "Lawson / exponential RK4 vs classical RK4: position error vs solve_ivp")
def bench_integrators(ctx: Context) -> None:
    report = ctx.report
    cases = CASES[:2] if ctx.quick else CASES
    fewest: dict[str, int | None] = {}
    for scheme, name in enumerate(SCHEMES):
        passing = []
        for hub_force, params, volts, seconds in cases:
            truth = reference(hub_force, params, volts, seconds)[:, :2]
            errors = []
            for n_sub in SUBSTEPS:
                states = trajectory(hub_force, params, volts, seconds, n_sub, scheme)
                errors.append(float(np.max(np.abs(states[:, :2] - truth)))
                              if np.all(np.isfinite(states)) else math.inf)
            passing.append({n for n, e in zip(SUBSTEPS, errors, strict=True) if e <= FIDELITY})
            report.note(f"{name:>13}, {hub_force} law, {volts} V, {seconds:g} s: max |x, y "
                        f"error| (m) by substeps " + ", ".join(
                            f"{n}: {e:.1e}" for n, e in zip(SUBSTEPS, errors, strict=True)))
        everywhere = sorted(set.intersection(*passing))
        fewest[name] = everywhere[0] if everywhere else None
        report.value(f"{name}: fewest substeps within 1e-6 m in every case",
                     float(fewest[name] or math.nan), "substeps",
                     "none up to 34" if fewest[name] is None else "")
    params = RobotParams(K2=0.99)
    cost = {name: median_seconds(lambda s=scheme: trajectory("wheel", params, (24.0, 24.0),
                                                              10.0, 17, s),
                                 ctx.repeats(7, 3), warmup=True)
            for scheme, name in enumerate(SCHEMES)}
    for name in SCHEMES[1:]:
        report.ratio(f"{name}: cost per substep / classical RK4's", cost[name],
                     cost[SCHEMES[0]], baseline="17 substeps each, 10 s, one robot")
