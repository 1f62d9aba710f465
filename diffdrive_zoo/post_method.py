"""The post's simulation method, ported literally: the baseline of ``scripts/benchmark.py``.

The source post (``seed/differential-drive-post.txt``) derives the robot with
``LagrangesMethod`` and the three rolling constraints as nonholonomic constraint equations,
substitutes d = 0, solves ``lm.rhs()`` symbolically for q', q'' and the three Lagrange
multipliers, appends the motor circuits, lambdifies the 15-row result with Dummy symbols
and integrates it with ``scipy.integrate.odeint``, the voltages looked up by ``interp`` in
a table sampled at the output times. Its 15 "states" are x, y, theta, phi1, phi2, their
five rates, lam1..lam3 (algebraic multipliers integrated as if they were states) and the
two motor currents.

The code below is the post's, cell by cell, changed only where today's libraries need it:

- ``LagrangesMethod(..., coneqs=...)`` is now ``nonhol_coneqs=...``;
- ``Matrix(sol.values())`` needs a list; the rows are put in the order the post printed
  (x', theta', y'), so lam1, lam2, lam3 multiply the same rows as in the post;
- ``lm.rhs()`` is built from the method's mass and forcing matrices, not from ``lm.eom``,
  so the post's ``lm.eom = lm.eom.subs({d: 0})`` no longer reaches it: d = 0 is substituted
  into ``mass_matrix_full`` and ``forcing_full``, which are then solved by ``LUsolve``,
  exactly what ``lm.rhs()`` does;
- ``scipy.array``, ``scipy.interp``, ``scipy.hstack`` ... were removed from scipy: numpy's.

Usage::

    rhs_func = build()                       # the symbolic part (about a second)
    xs = run(POST_VALUES_K2_099, (24, 24), 10.0, 1000, rhs_func=rhs_func)
    xs[-1, POST_STATE_NAMES.index("y")]      # about -2.44 m: the post's drift
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from scipy.integrate import odeint

POST_STATE_NAMES: tuple[str, ...] = (
    "x", "y", "theta", "phi1", "phi2",
    "x_dot", "y_dot", "theta_dot", "phi1_dot", "phi2_dot",
    "lam1", "lam2", "lam3", "i1", "i2",
)
"""The post's 15 integrated quantities, in its order (``dynamics`` in cell 22)."""

POST_PARAMETER_NAMES: tuple[str, ...] = ("Izz", "t_w", "m_w", "r", "m_b", "w", "R", "L", "K1", "K2")
"""The post's ``params`` list (cell 22): ours without d, which the post set to 0."""

POST_VALUES: tuple[float, ...] = (5, 0.15, 2.0, 0.15, 50.0, 0.6, 0.05, 0.0001, 1.0, 1.0)
"""The post's ``values`` (cell 22), SI units, ``POST_PARAMETER_NAMES`` order."""

POST_VALUES_K2_099: tuple[float, ...] = (5, 0.15, 2.0, 0.15, 50.0, 0.6, 0.05, 0.0001, 1.0, 0.99)
"""The post's ``values`` for the drift experiment (cell 27): motor 2 one per cent weaker."""

RhsFunction = Callable[..., np.ndarray]


@dataclasses.dataclass(frozen=True)
class PostLagranges:
    """What the post's cells 3-18 build: its LagrangesMethod and the symbols around it.

    Attributes:
        lm: the LagrangesMethod, equations formed (nonholonomic coneqs, hub forces).
        q, dq: (5, 1) coordinates (x, y, theta, phi1, phi2) and their rates.
        frame: the inertial frame N.
        bodies: (Wheel1, Wheel2, Body) rigid bodies.
        symbols: the constants by the post's names: r, m_w, t_w, w, d, m_b, Ixx, Iyy, Izz.
        torques: (tau_1, tau_2), the wheel torque symbols of the force list.
        constraint_matrix: (3, 5) the post's c, with coneqs = c dq.
    """

    lm: Any
    q: Any
    dq: Any
    frame: Any
    bodies: tuple
    symbols: dict[str, Any]
    torques: tuple
    constraint_matrix: Any


def lagranges_method(hub_force: str = "post") -> PostLagranges:
    """The post's cells 3-18, d symbolic: frames, bodies, rolling constraints, forces,
    Lagrange's equations. ``hub_force`` "post" is the post's r*tau at the hubs; "wheel"
    is the corrected tau/r (the only departure from the post, for the tests)."""
    from sympy import Matrix, solve, symbols
    from sympy.physics.mechanics import (
        LagrangesMethod,
        Lagrangian,
        Point,
        ReferenceFrame,
        RigidBody,
        dynamicsymbols,
        inertia,
    )

    if hub_force not in ("post", "wheel"):
        raise ValueError(f"hub_force must be 'post' or 'wheel', got {hub_force!r}")
    # Cells 3-8: frames, coordinates, points.
    N = ReferenceFrame("N")
    O = Point("O")
    O.set_vel(N, 0)
    theta = dynamicsymbols("theta")
    x, y = dynamicsymbols("x, y")
    phi1, phi2 = dynamicsymbols("phi_1, phi_2")
    q = Matrix([x, y, theta, phi1, phi2])
    dq = q.diff()
    r = symbols("r")
    m_w = symbols("m_w")
    t_w = symbols("t_w")
    w = symbols("w")
    d = symbols("d")
    m_b = symbols("m_b")
    Ixx, Iyy, Izz = symbols("Ixx, Iyy, Izz")
    R = N.orientnew("R", "Axis", [theta, N.z])
    Cw = O.locatenew("Cw", x * N.x + y * N.y)
    Cw.set_vel(N, x.diff() * N.x + y.diff() * N.y)
    H1 = Cw.locatenew("H1", -w * R.y)
    H2 = Cw.locatenew("H2", w * R.y)
    H1.v2pt_theory(Cw, N, R)
    H2.v2pt_theory(Cw, N, R)
    W1 = R.orientnew("W1", "Axis", [phi1, R.y])
    W2 = R.orientnew("W2", "Axis", [phi2, R.y])

    # Cells 9-10: bodies.
    Iw = inertia(R, m_w * (3 * r**2 + t_w**2) / 12, m_w * r**2 / 2, m_w * (3 * r**2 + t_w**2) / 12)
    Wheel1 = RigidBody("Wheel1", H1, W1, m_w, (Iw, H1))
    Wheel2 = RigidBody("Wheel2", H2, W2, m_w, (Iw, H2))
    Ib = inertia(R, Ixx, Iyy, Izz)
    Cm = Cw.locatenew("Cm", d * R.x)
    Cm.v2pt_theory(Cw, N, R)
    Body = RigidBody("Body", Cm, R, m_b, (Ib, Cm))

    # Cells 11-14: rolling constraints.
    C1 = H1.locatenew("C1", -r * R.z)
    C2 = H2.locatenew("C2", -r * R.z)
    C1.v2pt_theory(H1, N, W1)
    C2.v2pt_theory(H2, N, W2)
    con1 = C1.vel(N).express(N).args[0][0]
    con2 = C2.vel(N).express(N).args[0][0]
    constraints = con1.col_join(con2)
    sol = solve(constraints, dq[:3])
    order = [dq[0], dq[2], dq[1]]  # the post's (Python 2 dict) order: x', theta', y'
    sol_rhs = Matrix([sol[key] for key in order])
    sol_lhs = Matrix(order)
    c = (sol_rhs - sol_lhs).jacobian(dq[:5])
    coneqs = c * dq

    # Cells 15-18: forces at the hubs, Lagrange's equations.
    T1, T2 = symbols("tau_1, tau_2")
    if hub_force == "post":
        fl = [(H1, r * T1 * R.x), (H2, r * T2 * R.x)]
    else:
        fl = [(H1, T1 / r * R.x), (H2, T2 / r * R.x)]
    Lag = Lagrangian(N, Wheel1, Wheel2, Body)
    lm = LagrangesMethod(Lag, q, nonhol_coneqs=coneqs, forcelist=fl, frame=N)
    lm.form_lagranges_equations()
    constants = {"r": r, "m_w": m_w, "t_w": t_w, "w": w, "d": d, "m_b": m_b,
                 "Ixx": Ixx, "Iyy": Iyy, "Izz": Izz}
    return PostLagranges(lm, q, dq, N, (Wheel1, Wheel2, Body), constants, (T1, T2), c)


def build() -> RhsFunction:
    """Derive and lambdify the post's model, cells 2-23 (the symbolic part, ~1 s).

    Returns:
        ``rhs_func(*states15, V_1, V_2, *values10)`` -> (15, 1) array of the derivatives,
        states in ``POST_STATE_NAMES`` order, values in ``POST_PARAMETER_NAMES`` order.
    """
    from sympy import Dummy, Matrix, lambdify, symbols
    from sympy.physics.mechanics import dynamicsymbols

    post = lagranges_method("post")
    lm, q, dq = post.lm, post.q, post.dq
    d = post.symbols["d"]
    Izz, t_w, m_w, r, m_b, w = (post.symbols[k] for k in ("Izz", "t_w", "m_w", "r", "m_b", "w"))
    T1, T2 = post.torques
    phi1, phi2 = q[3], q[4]

    # Cell 20: d = 0, then the symbolic solve of lm.rhs() (LUsolve of the full matrices).
    rhs = lm.mass_matrix_full.subs({d: 0}).LUsolve(lm.forcing_full.subs({d: 0}))

    # Cells 21-22: motor model, appended; tau = K i.
    i_1, i_2 = dynamicsymbols("i_1, i_2")
    V_1, V_2 = symbols("V_1, V_2")
    R = symbols("R")  # noqa: N806 - the post reuses R for the coil resistance
    L = symbols("L")
    K1, K2 = symbols("K1, K2")
    di = Matrix([[-K1 / L * phi1.diff() - R / L * i_1 + V_1 / L],
                 [-K2 / L * phi2.diff() - R / L * i_2 + V_2 / L]])
    params = [Izz, t_w, m_w, r, m_b, w, R, L, K1, K2]
    dynamics = q.T.tolist()[0] + dq.T.tolist()[0] + lm.lam_vec.T.tolist()[0] + [i_1, i_2]
    inputs = [V_1, V_2]
    aug_rhs = rhs.col_join(di)
    aug_rhs = aug_rhs.subs({T1: K1 * i_1, T2: K2 * i_2})

    # Cell 23: Dummy symbols for the dynamic symbols, then lambdify.
    dummys = [Dummy() for _ in dynamics]
    dummydict = dict(zip(dynamics, dummys, strict=True))
    rhs_dummy = aug_rhs.subs(dummydict)
    assert not rhs_dummy.free_symbols - set(dummys) - set(inputs) - set(params), (
        f"unexpected free symbols {rhs_dummy.free_symbols - set(dummys + inputs + params)}"
    )
    return lambdify(dummys + inputs + params, rhs_dummy)


@functools.lru_cache(maxsize=1)
def default_rhs() -> RhsFunction:
    """:func:`build`, once per process."""
    return build()


def right_hand_side(x: np.ndarray, t: float, ts: np.ndarray, us: np.ndarray,
                    values: Sequence[float], rhs_func: RhsFunction) -> np.ndarray:
    """Cell 24: the rhs in odeint's form, the input interpolated from the table (ts, us).

    x: (15,) state; t: s; ts: (n,) s; us: (n, 2) V; values: the 10 post parameters.
    Returns the (15,) derivative.
    """
    u1 = np.interp(t, ts, us[:, 0])
    u2 = np.interp(t, ts, us[:, 1])
    arguments = np.hstack((x, u1, u2, values))
    dx = np.array(rhs_func(*arguments))
    return dx.reshape(dx.size)


def run(
    values: Sequence[float],
    voltages: Sequence[float] | np.ndarray,
    t_final: float,
    n_samples: int,
    *,
    rhs_func: RhsFunction | None = None,
) -> np.ndarray:
    """Cells 25-27: odeint from rest at the origin, sampled at linspace(0, t_final, n_samples).

    Args:
        values: the post's 10 parameters, ``POST_PARAMETER_NAMES`` order (SI units).
        voltages: V, a constant pair (V1, V2), or an (n_samples, 2) table at the sample times.
        t_final: s, > 0.
        n_samples: number of output times (the post used 1000 for 10 s, 3000 for 30 s), >= 2.
        rhs_func: the result of :func:`build`; default: built once per process.

    Returns:
        (n_samples, 15) states in ``POST_STATE_NAMES`` order, as odeint returned them.
    """
    values = [float(v) for v in values]
    if len(values) != len(POST_PARAMETER_NAMES) or not np.all(np.isfinite(values)):
        raise ValueError(f"values must be {len(POST_PARAMETER_NAMES)} finite numbers "
                         f"{POST_PARAMETER_NAMES}, got {values!r}")
    if not (np.isfinite(t_final) and t_final > 0):
        raise ValueError(f"t_final must be a finite number > 0 s, got {t_final!r}")
    if int(n_samples) != n_samples or n_samples < 2:
        raise ValueError(f"n_samples must be an integer >= 2, got {n_samples!r}")
    ts = np.linspace(0, t_final, int(n_samples))
    table = np.asarray(voltages, dtype=np.float64)
    if table.shape == (2,):
        table = np.tile(table, (len(ts), 1))
    if table.shape != (len(ts), 2) or not np.all(np.isfinite(table)):
        raise ValueError(f"voltages must be a finite pair or an ({n_samples}, 2) table, "
                         f"got shape {table.shape}")
    x0 = [0] * len(POST_STATE_NAMES)  # start out at origin, unmoving
    rhs_func = default_rhs() if rhs_func is None else rhs_func
    return odeint(right_hand_side, x0, ts, args=(ts, table, values, rhs_func))


def values_from_params(params: object) -> list[float]:
    """The post's 10 values from a :class:`diffdrive_gym.RobotParams` (its d must be 0)."""
    if params.d != 0.0:
        raise ValueError(f"the post's method needs d = 0 m, got d={params.d!r}")
    return [float(getattr(params, name)) for name in POST_PARAMETER_NAMES]
