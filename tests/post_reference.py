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

The derivation itself (cells 3-18) is ``scripts/post_method.lagranges_method``, the
same literal port the benchmark's baseline runs. It shares no code with
``diffdrive_gym.simulation.model`` (which eliminates the constraints by projection instead of
carrying multipliers); only the parameter order (``layout.PARAMETER_NAMES``) is common.
The motor model is the post's: i' = (V - K phi' - R i) / L and tau = K i.
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Callable

import numpy as np
import sympy as sp
from sympy import symbols
from sympy.physics.mechanics import dynamicsymbols, kinetic_energy

from diffdrive_gym.simulation.layout import HUB_FORCE_LAWS, PARAMETER_NAMES
from diffdrive_zoo import post_method  # the literal port of the post's cells 3-18


@dataclasses.dataclass(frozen=True)
class PostDerivation:
    """The lambdified products of the post's derivation for one hub-force law.

    All functions take positional arguments (q (5), q' (5), i (2), parameters (11,
    ``layout.PARAMETER_NAMES`` order)) unless noted; arrays broadcast.

    Attributes:
        hub_force: "post" (r*tau at the hubs, the post) or "wheel" (tau/r).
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

    # In [3]-[18]: frames, bodies, constraints, forces, Lagrange's equations: the
    # literal port shared with the benchmark's baseline (scripts/post_method.py).
    post = post_method.lagranges_method(hub_force)
    lm, q, dq, N = post.lm, post.q, post.dq, post.frame
    Wheel1, Wheel2, Body = post.bodies
    T1, T2 = post.torques
    c = post.constraint_matrix
    Izz, t_w, m_w, r, m_b, w, d, Ixx, Iyy = (
        post.symbols[k] for k in ("Izz", "t_w", "m_w", "r", "m_b", "w", "d", "Ixx", "Iyy"))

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
    c = np.array(derivation("post").coneqs_matrix(*state[:5], *params), dtype=np.float64)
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
    energy = derivation("post").kinetic_energy
    return np.broadcast_to(energy(*states[:, :5].T, *speeds.T, *params), len(states)).copy()
