"""Energy bookkeeping: why the default hub-force law is "wheel" and not the post's.

Each motor circuit obeys V i = R i^2 + d/dt(L i^2 / 2) + K phi' i: the back-EMF term
K phi' i is the electrical power turned into mechanical power. The rolling constraints do
no work, so the mechanics must receive exactly that power, and over a run

    integral (V1 i1 + V2 i2) dt = integral R (i1^2 + i2^2) dt + L (i1^2 + i2^2) / 2 + T.

The kinetic energy T is computed independently of the package's reduced mass matrix:
``sympy.physics.mechanics.kinetic_energy`` of the post's wheel and body RigidBody
objects (``tests/post_reference.py``), with q' from the post's constraint matrix.
"""

from __future__ import annotations

import numpy as np
import post_reference
import pytest
from scipy.integrate import simpson

from diffdrive_gym import RobotParams, simulate

PARAMS = RobotParams(K2=0.99, d=0.1)  # unequal motors, off-axle centre of mass
VOLTS = np.array([24.0, 20.0])  # turning, so every inertia term takes part
T_FINAL = 2.0  # s, the run accelerates from rest through the transient
DT = 5e-5  # s; Simpson's rule then resolves the 2 ms electrical transient (~1e-9)
CHECKPOINTS = (0.01, 0.2, 1.0, 2.0)  # s, in the transient and after; books must balance


def energy_books(hub_force: str, t_check: float) -> dict[str, float]:
    """J at ``t_check``: electrical input, resistive loss, magnetic and kinetic energy.

    Integrals by Simpson's rule on simulate()'s samples (RK4, DT). The run starts at
    rest with zero current, so the magnetic and kinetic energies start at 0.
    """
    trajectory = simulate(tuple(VOLTS), T_FINAL, params=PARAMS, hub_force=hub_force, dt=DT)
    k = int(round(t_check / DT))
    assert abs(trajectory.t[k] - t_check) < 1e-12
    t, states = trajectory.t[: k + 1], trajectory.states[: k + 1]
    currents = states[:, 7:9]
    return {
        "electrical": simpson(currents @ VOLTS, x=t),
        "resistive": simpson(PARAMS.R * np.sum(currents**2, axis=1), x=t),
        "magnetic": PARAMS.L * np.sum(currents[-1] ** 2) / 2,
        "kinetic": post_reference.kinetic_energy_along(states[-1], PARAMS.to_array())[0],
    }


@pytest.mark.parametrize("t_check", CHECKPOINTS)
def test_wheel_law_conserves_energy(t_check: float) -> None:
    """Under hub_force="wheel" (tau / r at the hub) the books balance to 1e-6 relative.

    The hub force K i / r along R.x at a hub moving at r phi' along R.x delivers K i phi',
    exactly the back-EMF power the circuit gives up.
    """
    books = energy_books("wheel", t_check)
    spent = books["resistive"] + books["magnetic"] + books["kinetic"]
    residual = (books["electrical"] - spent) / books["electrical"]
    assert abs(residual) <= 1e-6, f"energy residual {residual:.3g} of {books}"
    assert books["kinetic"] > 0.1 * books["electrical"]  # the kinetic term matters


@pytest.mark.parametrize("t_check", CHECKPOINTS)
def test_seed_law_does_not_conserve_energy(t_check: float) -> None:
    """Under hub_force="post" (the post's r * tau) the books are off by a factor 1/r^2.

    The post applies the force r * tau at the hub, a torque times a length (N m^2), not a
    force. Its generalized force on a wheel becomes (r * K i) * r = r^2 K i, so the
    mechanical power is r^2 K i phi' while the circuit still gives up K i phi' through
    its back-EMF: with r = 0.15 m only 2.25 % of the energy that leaves the circuits
    reaches the robot, and the rest disappears. That is why the default law is "wheel"
    (tau / r, the force a torque tau on a wheel of radius r exerts on the ground, the
    correction the post's upstream notebook later made), and "post" is kept only to
    reproduce the post's figures.
    """
    books = energy_books("post", t_check)
    delivered = books["electrical"] - books["resistive"] - books["magnetic"]
    spent = books["resistive"] + books["magnetic"] + books["kinetic"]
    residual = (books["electrical"] - spent) / books["electrical"]
    assert residual > 1e-3, "the balance fails, by far more than the 1e-6 tolerance"
    assert delivered / books["kinetic"] > 10.0, "the kinetic energy is short by a large factor"
    # ... by exactly the factor the dimensional error predicts (judged, as the balance
    # above, relative to the electrical input: `delivered` is a difference of two larger
    # numbers):
    assert abs(delivered - books["kinetic"] / PARAMS.r**2) <= 1e-6 * books["electrical"]
