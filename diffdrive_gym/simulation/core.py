"""Fixed-step RK4 over a batch of robots, each with its own parameters.

The kernels here are plain Python compiled by :mod:`diffdrive_gym.simulation.codegen` together with
the generated right-hand side ``rhs``. Arrays are float64 and C-contiguous:
states (n, 9), volts (n, 2), params (n, 11), in ``layout`` order.

The step size is not trusted to the user: the motor circuit's electrical pole (about
-R/L = -500 1/s with the post's values) makes explicit RK4 unstable above about 5.6 ms.
:func:`stable_substeps` picks the number of RK4 substeps per control step from the
eigenvalues of the model's Jacobian for the parameters actually in use, with a margin.
"""

from __future__ import annotations

import functools
import math
from types import ModuleType

import numpy as np

from diffdrive_gym.simulation.codegen import kernel, load_kernels, plain_kernels
from diffdrive_gym.simulation.generated import N_CONSTANTS, constants, rhs
from diffdrive_gym.simulation.layout import N_INPUTS, N_STATES, P_K1, P_K2, S_PHI1_DOT, S_PHI2_DOT

STABILITY_MARGIN = 2.0
"""The eigenvalues times this margin must lie inside RK4's stability region."""
MAX_SUBSTEP_SEARCH = 10_000
"""Substep counts tried above the first estimate before giving up (never reached in practice)."""


@kernel()
def rk4_step(s, v, c, h, k1, k2, k3, k4, tmp):
    """One classical RK4 step of h seconds for one robot, state s updated in place.

    c: the robot's ``constants(p, c)`` vector; k1..k4, tmp: scratch of s's shape.
    """
    n = N_STATES
    rhs(s, v, c, k1)
    for m in range(n):
        tmp[m] = s[m] + 0.5 * h * k1[m]
    rhs(tmp, v, c, k2)
    for m in range(n):
        tmp[m] = s[m] + 0.5 * h * k2[m]
    rhs(tmp, v, c, k3)
    for m in range(n):
        tmp[m] = s[m] + h * k3[m]
    rhs(tmp, v, c, k4)
    for m in range(n):
        s[m] += h / 6.0 * (k1[m] + 2.0 * k2[m] + 2.0 * k3[m] + k4[m])


@kernel("void(float64[:, ::1], float64[:, ::1], float64[:, ::1], float64, int64)")
def rk4_advance(states, volts, params, h, n_steps):
    """Advance every robot n_steps RK4 steps of h seconds, in place, volts held.

    Shapes: states (n, 9), volts (n, 2), params (n, 11).
    """
    scratch = np.empty((5, states.shape[1]))
    c = np.empty(N_CONSTANTS)
    for j in range(states.shape[0]):
        constants(params[j], c)
        for _ in range(n_steps):
            rk4_step(states[j], volts[j], c, h, scratch[0], scratch[1],
                     scratch[2], scratch[3], scratch[4])


@kernel("void(float64[:, ::1], float64[:, ::1], float64[::1], float64, int64)")
def rk4_trajectory(states, volts, params, h, n_sub):
    """Fill states[1:] from states[0] with one robot: sample k + 1 is n_sub RK4 steps of
    h seconds after sample k, volts[k] held over them.

    Shapes: states (n + 1, 9), volts (n, 2), params (11,).
    """
    scratch = np.empty((5, N_STATES))
    c = np.empty(N_CONSTANTS)
    constants(params, c)
    for k in range(volts.shape[0]):
        for m in range(N_STATES):  # element by element: numba compiles an array copy slowly
            states[k + 1, m] = states[k, m]
        for _ in range(n_sub):
            rk4_step(states[k + 1], volts[k], c, h, scratch[0], scratch[1],
                     scratch[2], scratch[3], scratch[4])


@kernel("void(float64[:, ::1], float64[:, ::1], float64[:, ::1], float64[:, ::1])")
def rhs_batch(states, volts, params, out):
    """The model's right-hand side for every robot: out (n, 9)."""
    c = np.empty(N_CONSTANTS)
    for j in range(states.shape[0]):
        constants(params[j], c)
        rhs(states[j], volts[j], c, out[j])


@kernel("void(float64[::1], float64[::1], float64[::1], float64[:, ::1])")
def rhs_jacobian(s, v, p, jac):
    """d rhs / d state by central differences: jac[i, k] = d f_i / d s_k, shape (9, 9)."""
    n = N_STATES
    c = np.empty(N_CONSTANTS)
    constants(p, c)
    probe = s.copy()
    forward = np.empty(n)
    backward = np.empty(n)
    for k in range(n):
        step = 1e-6 * max(1.0, abs(s[k]))
        probe[k] = s[k] + step
        rhs(probe, v, c, forward)
        probe[k] = s[k] - step
        rhs(probe, v, c, backward)
        probe[k] = s[k]
        for i in range(n):
            jac[i, k] = (forward[i] - backward[i]) / (2.0 * step)


CORE_KERNELS = (rk4_step, rk4_trajectory, rhs_jacobian)
"""What ``simulate()`` needs, and ``stable_substeps`` (which runs them as plain Python)."""
BATCH_KERNELS = (rk4_step, rk4_advance, rhs_batch)
"""The batched entry points (many robots, each with its own parameters)."""


def kernels(hub_force: str = "wheel") -> ModuleType:
    """``rk4_trajectory`` and ``rhs_jacobian`` for one hub-force law (``codegen.load_kernels``)."""
    return load_kernels(hub_force, CORE_KERNELS)


@functools.cache
def _plain_core(hub_force: str) -> ModuleType:
    """The core module run as plain Python, for the substep rule's Jacobians: three
    Jacobians per parameter row (54 ``rhs`` calls) take under 1 ms in Python, where
    compiling ``rhs_jacobian`` added 1.6 s to every cold start (the same arithmetic)."""
    return plain_kernels(hub_force, CORE_KERNELS)


def batch_kernels(hub_force: str = "wheel") -> ModuleType:
    """``rk4_advance`` and ``rhs_batch`` for one hub-force law."""
    return load_kernels(hub_force, BATCH_KERNELS)


def rk4_stability(z: np.ndarray) -> np.ndarray:
    """|R(z)| of classical RK4, R(z) = 1 + z + z^2/2 + z^3/6 + z^4/24."""
    return np.abs(1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24)


def _probe_states(params: np.ndarray, v_max: float) -> list[np.ndarray]:
    """Rest, full speed ahead and spinning on the spot: where the fastest poles sit."""
    k_min = float(np.min(params[:, [P_K1, P_K2]]))
    top_rate = v_max / k_min  # rad/s, no-load wheel rate at full voltage
    rest = np.zeros(N_STATES)
    ahead = rest.copy()
    ahead[[S_PHI1_DOT, S_PHI2_DOT]] = top_rate
    spin = rest.copy()
    spin[[S_PHI1_DOT, S_PHI2_DOT]] = (top_rate, -top_rate)
    return [rest, ahead, spin]


def fastest_eigenvalues(params: np.ndarray, v_max: float, hub_force: str = "wheel") -> np.ndarray:
    """All eigenvalues (1/s) of the Jacobian at the probe states for each robot's params."""
    params = np.ascontiguousarray(np.atleast_2d(params), dtype=np.float64)
    core = _plain_core(hub_force)
    jac = np.empty((N_STATES, N_STATES))
    volts = np.zeros(N_INPUTS)
    eigenvalues = []
    for row in np.unique(params, axis=0):
        for state in _probe_states(params, v_max):
            core.rhs_jacobian(state, volts, row, jac)
            eigenvalues.append(np.linalg.eigvals(jac))
    return np.concatenate(eigenvalues)


def stable_substeps(
    params: np.ndarray,
    control_dt: float,
    v_max: float,
    hub_force: str = "wheel",
    margin: float = STABILITY_MARGIN,
) -> int:
    """Fewest RK4 substeps per control step that keep margin * lambda * h stable.

    params: (n, 11) every parameter row the integrator will see; v_max: V, the largest
    voltage magnitude applied (sets the probe speeds). A pure function of its arguments,
    memoised: repeated calls with the same robots cost a dictionary look-up.
    """
    rows = np.ascontiguousarray(np.atleast_2d(params), dtype=np.float64)
    if len(rows) > 1:
        rows = np.unique(rows, axis=0)  # (np.unique costs 40 us; one robot skips it)
    return _stable_substeps(rows.tobytes(), rows.shape, float(control_dt), float(v_max),
                            hub_force, float(margin))


@functools.lru_cache(maxsize=1024)
def _stable_substeps(rows_bytes: bytes, shape: tuple[int, int], control_dt: float,
                     v_max: float, hub_force: str, margin: float) -> int:
    rows = np.frombuffer(rows_bytes).reshape(shape)
    eigenvalues = fastest_eigenvalues(rows, v_max, hub_force)
    largest = float(np.max(np.abs(eigenvalues)))
    if not math.isfinite(largest):
        raise ValueError("params give a non-finite Jacobian; check RobotParams")
    # Decaying modes must not be amplified; a growing mode (e.g. the centre of mass behind
    # the axle, d < 0, makes straight driving unstable) only needs its growth resolved.
    decaying = eigenvalues[eigenvalues.real <= 0.0]
    growing = eigenvalues[eigenvalues.real > 0.0]
    n = max(1, math.ceil(control_dt * largest * margin / 2.83))
    for _ in range(MAX_SUBSTEP_SEARCH):
        z_decaying = margin * decaying * control_dt / n
        z_growing = margin * growing * control_dt / n
        if (np.all(rk4_stability(z_decaying) <= 1.0 + 1e-12)
                and np.all(np.abs(z_growing) <= 1.0)):
            return n
        n += 1
    raise ValueError(
        f"no RK4 step up to {control_dt / n:.3g} s is stable for these params "
        f"(fastest pole {largest:.3g} 1/s); check RobotParams"
    )
