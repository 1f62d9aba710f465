"""The robot's equations of motion, derived with ``sympy.physics.mechanics``.

Same modelling as the post: inertial frame N, body frame R rotated by theta about N.z,
wheel-base centre Cw at (x, y), hubs H1 = Cw - w R.y and H2 = Cw + w R.y, wheel frames
rotated by phi_i about R.y, solid-cylinder wheels, a body whose centre of mass sits a
distance d ahead of the axle, and rolling without slipping at the contact points
C_i = H_i - r R.z.

Unlike the post, the rolling constraints are eliminated rather than carried as Lagrange
multipliers: the unconstrained Lagrange equations M(q) q'' = f(q, q') are projected onto
the admissible motions q' = S(theta) u, with the wheel rates u = (phi1', phi2') as the
independent speeds (Lagrange-d'Alembert). The reduced 2 x 2 mass matrix is constant, so
the solve is instant for any d. Adding the motor circuits L i' = V - K phi' - R i gives
the minimal first-order system x' = f(x, V, p) with 9 states (``layout.STATE_NAMES``).

This is the only module that imports sympy; it runs once and its product is cached by
``codegen``.
"""

from __future__ import annotations

import dataclasses
import functools

import sympy as sp
from sympy.physics.mechanics import (
    LagrangesMethod,
    Lagrangian,
    Point,
    ReferenceFrame,
    RigidBody,
    dynamicsymbols,
    inertia,
)

from diffdrive_gym.simulation.layout import (
    INPUT_NAMES,
    PARAMETER_NAMES,
    STATE_NAMES,
    check_hub_force,
)


@dataclasses.dataclass(frozen=True)
class FirstOrderModel:
    """x' = rhs(x, V, p) in plain symbols, ready for code generation.

    Attributes:
        hub_force: the force law at the hubs, "wheel" (tau/r) or "post" (r*tau).
        states: the 9 state symbols, ``layout.STATE_NAMES`` order.
        inputs: the 2 voltage symbols (V1, V2).
        parameters: the 11 parameter symbols, ``layout.PARAMETER_NAMES`` order.
        rhs: (9, 1) matrix of the state derivatives.
        mass_matrix: (2, 2) reduced mass matrix for the wheel rates, kg m^2.
        forcing: (2, 1) reduced generalized forces (motor + velocity terms), N m.
    """

    hub_force: str
    states: tuple[sp.Symbol, ...]
    inputs: tuple[sp.Symbol, ...]
    parameters: tuple[sp.Symbol, ...]
    rhs: sp.Matrix
    mass_matrix: sp.Matrix
    forcing: sp.Matrix


def hub_force_magnitude(hub_force: str, torque: sp.Expr, r: sp.Expr) -> sp.Expr:
    """Force along R.x at a hub for a motor torque, N.

    "wheel": tau / r, the force a torque tau on a wheel of radius r exerts through the
    ground (physically consistent; default). "post": r * tau, exactly as in the post
    (dimensionally a torque times a length; kept to reproduce the post's figures).
    """
    return torque / r if check_hub_force(hub_force) == "wheel" else r * torque


def _tidy(matrix: sp.Matrix) -> sp.Matrix:
    """Cancel cos^2 + sin^2 and collect; a second where ``simplify`` takes several."""
    return matrix.applyfunc(lambda e: sp.factor_terms(sp.trigsimp(sp.expand(e))))


@functools.cache
def derive(hub_force: str = "wheel") -> FirstOrderModel:
    """Derive the minimal first-order model for one hub-force law (about a second)."""
    hub_force = check_hub_force(hub_force)
    t = dynamicsymbols._t
    x, y, theta, phi1, phi2 = dynamicsymbols("x y theta phi1 phi2")
    u1, u2 = dynamicsymbols("phi1_dot phi2_dot")
    i1, i2 = dynamicsymbols("i1 i2")
    params = sp.symbols(" ".join(PARAMETER_NAMES), real=True)
    Izz, t_w, m_w, r, m_b, w, d, R, L, K1, K2 = params
    Ixx, Iyy = sp.symbols("Ixx Iyy", real=True)  # planar motion: they drop out
    V1, V2 = sp.symbols(" ".join(INPUT_NAMES), real=True)

    N = ReferenceFrame("N")
    O = Point("O")
    O.set_vel(N, 0)
    body_frame = N.orientnew("R", "Axis", [theta, N.z])
    Cw = O.locatenew("Cw", x * N.x + y * N.y)
    Cw.set_vel(N, x.diff(t) * N.x + y.diff(t) * N.y)
    H1 = Cw.locatenew("H1", -w * body_frame.y)
    H2 = Cw.locatenew("H2", w * body_frame.y)
    H1.v2pt_theory(Cw, N, body_frame)
    H2.v2pt_theory(Cw, N, body_frame)
    W1 = body_frame.orientnew("W1", "Axis", [phi1, body_frame.y])
    W2 = body_frame.orientnew("W2", "Axis", [phi2, body_frame.y])
    wheel_inertia = inertia(
        body_frame, m_w * (3 * r**2 + t_w**2) / 12, m_w * r**2 / 2, m_w * (3 * r**2 + t_w**2) / 12
    )
    wheel1 = RigidBody("Wheel1", H1, W1, m_w, (wheel_inertia, H1))
    wheel2 = RigidBody("Wheel2", H2, W2, m_w, (wheel_inertia, H2))
    Cm = Cw.locatenew("Cm", d * body_frame.x)
    Cm.v2pt_theory(Cw, N, body_frame)
    body = RigidBody("Body", Cm, body_frame, m_b, (inertia(body_frame, Ixx, Iyy, Izz), Cm))

    loads = [
        (H1, hub_force_magnitude(hub_force, K1 * i1, r) * body_frame.x),
        (H2, hub_force_magnitude(hub_force, K2 * i2, r) * body_frame.x),
    ]
    q = sp.Matrix([x, y, theta, phi1, phi2])
    lagranges = LagrangesMethod(
        Lagrangian(N, wheel1, wheel2, body), q, forcelist=loads, frame=N
    )
    lagranges.form_lagranges_equations()

    # Admissible motions: rolling without slipping gives q' = S(theta) u.
    u = sp.Matrix([u1, u2])
    S = sp.Matrix([
        [r / 2 * sp.cos(theta), r / 2 * sp.cos(theta)],
        [r / 2 * sp.sin(theta), r / 2 * sp.sin(theta)],
        [r / (2 * w), -r / (2 * w)],
        [1, 0],
        [0, 1],
    ])
    qdot = q.diff(t)
    to_speeds = dict(zip(qdot, S * u, strict=True))
    S_dot = S.diff(t).subs(to_speeds)
    M = lagranges.mass_matrix
    mass_matrix = _tidy(S.T * M * S)
    forcing = _tidy(S.T * (lagranges.forcing.subs(to_speeds) - M * S_dot * u))
    wheel_accelerations = mass_matrix.LUsolve(forcing)

    motor_current_rates = sp.Matrix([
        (V1 - K1 * u1 - R * i1) / L,
        (V2 - K2 * u2 - R * i2) / L,
    ])
    rhs_dynamic = sp.Matrix.vstack(S * u, wheel_accelerations, motor_current_rates)

    state_symbols = sp.symbols(" ".join(STATE_NAMES), real=True)
    to_plain = dict(zip([x, y, theta, phi1, phi2, u1, u2, i1, i2], state_symbols, strict=True))
    rhs = rhs_dynamic.subs(to_plain)
    free = rhs.free_symbols | mass_matrix.free_symbols
    assert not free & {Ixx, Iyy}, "planar dynamics must not depend on Ixx, Iyy"
    return FirstOrderModel(
        hub_force=hub_force,
        states=tuple(state_symbols),
        inputs=(V1, V2),
        parameters=tuple(params),
        rhs=rhs,
        mass_matrix=mass_matrix,
        forcing=forcing.subs(to_plain),
    )
