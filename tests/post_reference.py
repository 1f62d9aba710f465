"""A literal port of the post's LagrangesMethod derivation, as an independent reference.

The post (``shared/seed/differential-drive-post.txt``) builds the robot from frames,
points and rigid bodies, turns the rolling constraints into a constraint matrix with
``solve`` + ``jacobian``, hands ``coneqs`` and a force list to ``LagrangesMethod`` and
integrates the multipliers as if they were states. This port follows it step by step,
with two departures that keep it usable as a test oracle:

- ``d`` stays symbolic (the post substituted d = 0 because ``lm.rhs()`` took an hour);
- ``lm.rhs()`` is not called: the full mass matrix and forcing vector (multiplier rows
  included) are lambdified and the linear system is solved numerically per state for
  (q', q'', lambda) with ``numpy.linalg.solve``.

It shares no code with ``diffdrive_gym.model`` (which eliminates the constraints by
projection instead of carrying multipliers); only the parameter order
(``layout.PARAMETER_NAMES``) is common. The motor model is the post's:
i' = (V - K phi' - R i) / L and tau = K i.
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Callable

import numpy as np
import sympy as sp
from sympy import Matrix, solve, symbols
from sympy.physics.mechanics import (
    LagrangesMethod,
    Lagrangian,
    Point,
    ReferenceFrame,
    RigidBody,
    dynamicsymbols,
    inertia,
    kinetic_energy,
)

from diffdrive_gym.layout import HUB_FORCE_LAWS, PARAMETER_NAMES


@dataclasses.dataclass(frozen=True)
class PostDerivation:
    """The lambdified products of the post's derivation for one hub-force law.

    All functions take positional arguments (q (5), q' (5), i (2), parameters (11,
    ``layout.PARAMETER_NAMES`` order)) unless noted; arrays broadcast.

    Attributes:
        hub_force: "seed" (r*tau at the hubs, the post) or "wheel" (tau/r).
        mass_matrix_full: (13, 13) ``lm.mass_matrix_full`` for unknowns (q', q'', lambda).
        forcing_full: (13,) ``lm.forcing_full``.
        coneqs_matrix: (3, 5) the post's constraint matrix ``c`` of (q, params).
        kinetic_energy: J, total kinetic energy of the wheels and body of (q, q', params).
    """

    hub_force: str
    mass_matrix_full: Callable[..., list]
    forcing_full: Callable[..., list]
    coneqs_matrix: Callable[..., list]
    kinetic_energy: Callable[..., float]


@functools.cache  # = lru_cache(maxsize=None): one derivation per law per session
def derivation(hub_force: str) -> PostDerivation:
    """Run the post's derivation (d symbolic) once per hub-force law, a few seconds."""
    if hub_force not in HUB_FORCE_LAWS:
        raise ValueError(f"hub_force must be one of {HUB_FORCE_LAWS}, got {hub_force!r}")

    # In [3]: inertial frame and origin.
    N = ReferenceFrame("N")
    O = Point("O")
    O.set_vel(N, 0)

    # In [4]: generalized coordinates.
    theta = dynamicsymbols("theta")
    x, y = dynamicsymbols("x, y")
    phi1, phi2 = dynamicsymbols("phi_1, phi_2")
    q = Matrix([x, y, theta, phi1, phi2])
    dq = q.diff()

    # In [5]: constants.
    r = symbols("r")
    m_w = symbols("m_w")
    t_w = symbols("t_w")
    w = symbols("w")
    d = symbols("d")
    m_b = symbols("m_b")
    Ixx, Iyy, Izz = symbols("Ixx, Iyy, Izz")

    # In [6]-[7]: robot frame, wheel-base centre, hubs.
    R = N.orientnew("R", "Axis", [theta, N.z])
    Cw = O.locatenew("Cw", x * N.x + y * N.y)
    Cw.set_vel(N, x.diff() * N.x + y.diff() * N.y)
    H1 = Cw.locatenew("H1", -w * R.y)
    H2 = Cw.locatenew("H2", w * R.y)
    H1.v2pt_theory(Cw, N, R)
    H2.v2pt_theory(Cw, N, R)

    # In [8]-[10]: wheel frames and rigid bodies.
    W1 = R.orientnew("W1", "Axis", [phi1, R.y])
    W2 = R.orientnew("W2", "Axis", [phi2, R.y])
    Iw = inertia(R, m_w * (3 * r**2 + t_w**2) / 12, m_w * r**2 / 2,
                 m_w * (3 * r**2 + t_w**2) / 12)
    Wheel1 = RigidBody("Wheel1", H1, W1, m_w, (Iw, H1))
    Wheel2 = RigidBody("Wheel2", H2, W2, m_w, (Iw, H2))
    Ib = inertia(R, Ixx, Iyy, Izz)
    Cm = Cw.locatenew("Cm", d * R.x)
    Cm.v2pt_theory(Cw, N, R)
    Body = RigidBody("Body", Cm, R, m_b, (Ib, Cm))

    # In [11]-[14]: contact points, constraint matrix via solve + jacobian, coneqs.
    C1 = H1.locatenew("C1", -r * R.z)
    C2 = H2.locatenew("C2", -r * R.z)
    C1.v2pt_theory(H1, N, W1)
    C2.v2pt_theory(H2, N, W2)
    con1 = C1.vel(N).express(N).args[0][0]
    con2 = C2.vel(N).express(N).args[0][0]
    constraints = con1.col_join(con2)
    sol = solve(constraints, dq[:3])
    sol_rhs = Matrix(list(sol.values()))
    sol_lhs = Matrix(list(sol.keys()))
    c = (sol_rhs - sol_lhs).jacobian(dq[:5])
    coneqs = c * dq

    # In [15]: hub forces; the post's law is r*tau, the corrected one tau/r.
    T1, T2 = symbols("tau_1, tau_2")
    if hub_force == "seed":
        fl = [(H1, r * T1 * R.x), (H2, r * T2 * R.x)]
    else:
        fl = [(H1, T1 / r * R.x), (H2, T2 / r * R.x)]

    # In [16]-[18]: Lagrangian and LagrangesMethod with the constraints.
    Lag = Lagrangian(N, Wheel1, Wheel2, Body)
    # The post's keyword ``coneqs`` is spelled ``nonhol_coneqs`` since SymPy 1.0.
    lm = LagrangesMethod(Lag, q, nonhol_coneqs=coneqs, forcelist=fl, frame=N)
    lm.form_lagranges_equations()

    # In [21]: motor model, tau = K i (the current equations are evaluated numerically).
    i_1, i_2 = dynamicsymbols("i_1, i_2")
    R_coil, L_coil = symbols("R, L")
    K1, K2 = symbols("K1, K2")
    by_name = {"Izz": Izz, "t_w": t_w, "m_w": m_w, "r": r, "m_b": m_b, "w": w, "d": d,
               "R": R_coil, "L": L_coil, "K1": K1, "K2": K2}
    params = [by_name[name] for name in PARAMETER_NAMES]
    torques = {T1: K1 * i_1, T2: K2 * i_2}

    # Plain symbols for lambdify: speeds first, so Derivative(x(t)) is not turned
    # into Derivative(x_plain) by substituting x(t).
    q_plain = symbols("q0:5")
    dq_plain = symbols("dq0:5")
    i_plain = symbols("i0:2")
    speeds = dict(zip(dq, dq_plain, strict=True))
    coordinates = {**dict(zip(q, q_plain, strict=True)), i_1: i_plain[0], i_2: i_plain[1]}

    def plain(expr: sp.Expr) -> sp.Expr:
        return expr.subs(torques).subs(speeds).subs(coordinates)

    mass_full = plain(lm.mass_matrix_full)
    forcing_full = plain(lm.forcing_full)
    energy = plain(kinetic_energy(N, Wheel1, Wheel2, Body))
    leftover = (mass_full.free_symbols | forcing_full.free_symbols | energy.free_symbols)
    assert not leftover & {Ixx, Iyy}, "planar motion: Ixx, Iyy must drop out"
    assert sp.Symbol("t") not in leftover, "a time-dependent symbol was not replaced"

    args = [*q_plain, *dq_plain, *i_plain, *params]
    energy_args = [*q_plain, *dq_plain, *params]
    return PostDerivation(
        hub_force=hub_force,
        mass_matrix_full=sp.lambdify(args, mass_full, "numpy", cse=True),
        forcing_full=sp.lambdify(args, forcing_full, "numpy", cse=True),
        coneqs_matrix=sp.lambdify([*q_plain, *params], plain(c), "numpy"),
        kinetic_energy=sp.lambdify(energy_args, energy, "numpy", cse=True),
    )


def constrained_speeds(state: np.ndarray, params: np.ndarray) -> np.ndarray:
    """q' = (x', y', theta', phi1', phi2') from the post's coneqs, shape (5,).

    state: (9,) in ``layout.STATE_NAMES`` order; params: (11,).
    The coneqs c q' = 0 are linear in (x', y', theta') given the wheel rates.
    """
    c = np.array(derivation("seed").coneqs_matrix(*state[:5], *params), dtype=np.float64)
    wheel_rates = state[5:7]
    # c[:, :3] (x', y', theta') + c[:, 3:] (phi1', phi2') = 0
    body_rates = np.linalg.solve(c[:, :3], -c[:, 3:] @ wheel_rates)
    return np.concatenate([body_rates, wheel_rates])


def accelerations_and_multipliers(
    state: np.ndarray, volts: np.ndarray, params: np.ndarray, hub_force: str
) -> tuple[np.ndarray, np.ndarray]:
    """q'' (5,) in rad/s^2 or m/s^2 and the three multipliers lambda (3,) at one state.

    Solves the post's ``mass_matrix_full @ (q', q'', lambda) = forcing_full``.
    ``volts`` is unused by the mechanics (the torques are K i) but kept for symmetry.
    """
    del volts
    model = derivation(hub_force)
    speeds = constrained_speeds(state, params)
    args = (*state[:5], *speeds, *state[7:9], *params)
    mass = np.array(model.mass_matrix_full(*args), dtype=np.float64)
    forcing = np.array(model.forcing_full(*args), dtype=np.float64).reshape(-1)
    unknowns = np.linalg.solve(mass, forcing)
    return unknowns[5:10], unknowns[10:13]


def state_derivative(
    state: np.ndarray, volts: np.ndarray, params: np.ndarray, hub_force: str
) -> np.ndarray:
    """The 9-state derivative (x', y', theta', phi1', phi2', phi1'', phi2'', i1', i2').

    state: (9,) ``layout.STATE_NAMES`` order; volts: (2,) V; params: (11,)
    ``layout.PARAMETER_NAMES`` order. x', y', theta' come from the constraints, the
    wheel accelerations from the post's LagrangesMethod, the currents from the post's
    motor model i' = (V - K phi' - R i) / L.
    """
    state = np.asarray(state, dtype=np.float64)
    volts = np.asarray(volts, dtype=np.float64)
    params = np.asarray(params, dtype=np.float64)
    p = dict(zip(PARAMETER_NAMES, params, strict=True))
    speeds = constrained_speeds(state, params)
    qdd, _ = accelerations_and_multipliers(state, volts, params, hub_force)
    phi_dot = state[5:7]
    currents = state[7:9]
    motor_k = np.array([p["K1"], p["K2"]])
    current_rates = (volts - motor_k * phi_dot - p["R"] * currents) / p["L"]
    return np.concatenate([speeds[:3], phi_dot, qdd[3:5], current_rates])


def kinetic_energy_along(states: np.ndarray, params: np.ndarray) -> np.ndarray:
    """J, the post's kinetic energy of wheels + body at each state, states (n, 9) -> (n,).

    q' comes from the post's constraint matrix, not from our reduced model.
    """
    states = np.atleast_2d(np.asarray(states, dtype=np.float64))
    speeds = np.array([constrained_speeds(s, params) for s in states])
    energy = derivation("seed").kinetic_energy
    return np.broadcast_to(energy(*states[:, :5].T, *speeds.T, *params), len(states)).copy()
