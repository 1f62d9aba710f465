"""Discrete LQR with integral action, designed on the symbolically linearised model; on the
path task with curvature feed-forward."""

from __future__ import annotations

import dataclasses
import functools
from typing import Any

import numpy as np
import scipy.linalg

from agents.base import (
    Agent,
    EnvSettings,
    Integrator,
    curvature_ahead,
    decode_rows,
)
from diffdrive_gym.simulation.layout import STATE_NAMES
from diffdrive_gym.simulation.linearize import LinearModel, linearize
from diffdrive_gym.tasks.tracking.task import INTEGRAL_LIMIT
from diffdrive_gym.validation import check_fields, coerce_dataclass, positive_number

ERROR_STATES: tuple[str, ...] = ("y", "theta", "phi1_dot", "phi2_dot", "i1", "i2")
"""The model states the controller feeds back (deviations from straight driving)."""
INTEGRAL_STATES: tuple[str, ...] = ("cross_track_integral", "speed_integral")
"""Integrators appended to the error state: int e dt (m s) and int (v - v_ref) dt (m)."""
_KEEP = [STATE_NAMES.index(name) for name in ERROR_STATES]
_RATES = [STATE_NAMES.index("phi1_dot"), STATE_NAMES.index("phi2_dot")]
_CURRENTS = [STATE_NAMES.index("i1"), STATE_NAMES.index("i2")]
_DROP = [k for k in range(len(STATE_NAMES)) if k not in _KEEP]


@dataclasses.dataclass(frozen=True)
class LQRWeights:
    """Bryson's rule: Q = diag(1 / max^2) per state, R = diag(1 / max^2) per input.

    Each field is the deviation that is as costly as the others at their maximum:

    | field | default | unit | weights |
    |-------|---------|------|---------|
    | ``cross_track`` | 0.05 | m | cross-track error e |
    | ``heading`` | 0.1 | rad | heading error |
    | ``wheel_rate`` | 2.0 | rad/s | each wheel rate about v_ref / r (0.3 m/s at r = 0.15 m) |
    | ``current`` | 200.0 | A | each motor current (barely weighted) |
    | ``cross_track_integral`` | 0.05 | m s | int e dt (removes the yaw-rate bias of K1 != K2) |
    | ``speed_integral`` | 0.1 | m | int (v - v_ref) dt (removes the speed bias) |
    | ``voltage`` | 4.0 | V | each voltage about its steady value |

    Tuned on the nominal robot ("wheel" law, v_ref = 2 m/s, control_dt = 0.05 s): the
    closed-loop modes are the lateral pair at -2.9 +- 2.0j 1/s, the speed mode at
    -1.9 1/s, the integral mode at -1.0 1/s and the wheel/current modes beyond -60 1/s;
    steady-state errors vanish under motor mismatch, and the env's 0.5 m / 0.3 rad
    starts saturate the voltages in about 1 % of the steps, overshooting the line by
    at most a few cm.
    """

    cross_track: float = 0.05
    heading: float = 0.1
    wheel_rate: float = 2.0
    current: float = 200.0
    cross_track_integral: float = 0.05
    speed_integral: float = 0.1
    voltage: float = 4.0

    def __post_init__(self) -> None:
        check_fields(self)

    def q_matrix(self) -> np.ndarray:
        """(8, 8) state weight for (e, theta, phi1', phi2', i1, i2, int e, int dv)."""
        maxima = [self.cross_track, self.heading, self.wheel_rate, self.wheel_rate,
                  self.current, self.current, self.cross_track_integral, self.speed_integral]
        return np.diag(1.0 / np.square(maxima))

    def r_matrix(self) -> np.ndarray:
        """(2, 2) input weight for (V1, V2)."""
        return np.eye(2) / self.voltage**2


@dataclasses.dataclass(frozen=True)
class LQRDesign:
    """The controller dV = -gain @ z of one (robot, hub force, v_ref, control_dt, weights).

    Attributes:
        gain: (2, 8) V per unit of z = (e m, theta rad, phi1' - phi0' rad/s,
            phi2' - phi0' rad/s, i1 - i0 A, i2 - i0 A, int e dt m s, int (v - v_ref) dt m).
        state: (9,) the operating point x0 (``linearize.LinearModel.state``).
        volts: (2,) V, the steady voltages V0.
        a_discrete: (8, 8), b_discrete: (8, 2): the augmented zero-order-hold model.
        closed_loop_poles: (8,) eigenvalues of a_discrete - b_discrete @ gain (|.| < 1).
        model: the continuous linearisation it came from.
    """

    gain: np.ndarray
    state: np.ndarray
    volts: np.ndarray
    a_discrete: np.ndarray
    b_discrete: np.ndarray
    closed_loop_poles: np.ndarray
    model: LinearModel


def error_model(model: LinearModel) -> tuple[np.ndarray, np.ndarray]:
    """The continuous (A, B) on the error states (6, 6), (6, 2).

    x, phi1 and phi2 do not enter the dynamics of the kept states (checked), so they are
    dropped: they are neither observable from the line's point of view nor needed.
    """
    a, b = model.A, model.B
    if np.any(a[np.ix_(_KEEP, _DROP)] != 0.0):
        raise ValueError("the error states are not closed under the linearised dynamics")
    return a[np.ix_(_KEEP, _KEEP)], b[_KEEP]


def zero_order_hold(a: np.ndarray, b: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact discretisation with the input held over dt: x+ = Ad x + Bd u."""
    n, m = b.shape
    block = np.zeros((n + m, n + m))
    block[:n, :n] = a
    block[:n, n:] = b
    expm = scipy.linalg.expm(block * dt)
    return expm[:n, :n], expm[:n, n:]


def augment_integrators(
    ad: np.ndarray, bd: np.ndarray, c: np.ndarray, dt: float
) -> tuple[np.ndarray, np.ndarray]:
    """Append integrators I+ = I + dt * C x+, the env's rule for its cross-track integral.

    c: (n_int, n) outputs to integrate. Returns the (n + n_int) augmented (A, B).
    """
    n, n_int = ad.shape[0], c.shape[0]
    a_aug = np.zeros((n + n_int, n + n_int))
    a_aug[:n, :n] = ad
    a_aug[n:, :n] = dt * c @ ad
    a_aug[n:, n:] = np.eye(n_int)
    b_aug = np.vstack([bd, dt * c @ bd])
    return a_aug, b_aug


def discrete_lqr(a: np.ndarray, b: np.ndarray, q: np.ndarray, r: np.ndarray) -> np.ndarray:
    """Gain K of u = -K x minimising sum x'Qx + u'Ru for x+ = A x + B u (scipy DARE)."""
    p = scipy.linalg.solve_discrete_are(a, b, q, r)
    return np.linalg.solve(r + b.T @ p @ b, b.T @ p @ a)


@functools.lru_cache(maxsize=32)
def design(settings: EnvSettings, weights: LQRWeights) -> LQRDesign:
    """The LQR design for one env and weights (cached: fast after the first time)."""
    model = linearize(settings.params, settings.hub_force, settings.v_ref)
    a, b = error_model(model)
    ad, bd = zero_order_hold(a, b, settings.control_dt)
    r = settings.params.r
    outputs = np.array([[1.0, 0, 0, 0, 0, 0],  # e = y for the line along +x
                        [0, 0, r / 2, r / 2, 0, 0]])  # v - v_ref = r (dphi1' + dphi2') / 2
    a_aug, b_aug = augment_integrators(ad, bd, outputs, settings.control_dt)
    gain = discrete_lqr(a_aug, b_aug, weights.q_matrix(), weights.r_matrix())
    poles = np.linalg.eigvals(a_aug - b_aug @ gain)
    for array in (gain, a_aug, b_aug, poles):
        array.setflags(write=False)
    return LQRDesign(gain, model.state, model.volts, a_aug, b_aug, poles, model)


class LQRAgent(Agent):
    """Discrete-time LQR with integral action on the symbolically linearised model.

    Design (:func:`design`): the minimal model is linearised about straight driving at
    v_ref (:func:`diffdrive_gym.simulation.linearize.linearize`, nominal K1 = K2 = 1), reduced to
    the error state (e, theta, phi1', phi2', i1, i2), discretised with a zero-order hold
    at ``control_dt``, augmented with two integrators (of the cross-track error and of
    the speed error, updated like the env's cross-track integral, obs 11) and closed
    with the gain of the discrete algebraic Riccati equation, weights
    :class:`LQRWeights`.

    Why discrete: the agent acts every 0.05 s and holds the voltages in between. That is
    not fast compared with the plant: the slower mechanical (wheel-speed) pole is at
    -34 1/s ("wheel" law), so exp(-34 * 0.05) = 0.18 per step, and the other mechanical
    pole (-116 1/s) and the electrical ones (-384, -466 1/s) lie beyond the 63 rad/s
    Nyquist frequency. A continuous-time design assumes feedback that
    reacts instantly and puts high gain on these fast modes; sampled at 0.05 s that gain
    overshoots and can destabilise them: with these weights, the continuous-time LQR
    gain run at 0.05 s gives a closed-loop pole of modulus 1.6 (unstable). The
    zero-order-hold model is exact at the sampling instants, so the DARE gain is optimal
    and stabilising for the loop as it actually runs (largest pole modulus 0.95).

    Per step: z from the observation, V = V0 - gain @ z (each product summed in z's
    order, as the C export does, so a row's action does not depend on the batch it is
    in), action = V / v_max clipped to [-1, 1]. The integrators are the agent's own, one
    per row of a batch, reset by :meth:`~agents.base.Agent.reset`, with
    anti-windup: the cross-track error is integrated only while abs(e) <=
    ``integral_band`` m (0.1; a 0.5 m start would otherwise wind it up and overshoot
    the line by about 12 cm instead of 2 to 3 cm) and the integral is clipped to +-2 m s
    like the env's; the speed integral is clipped to +-``SPEED_INTEGRAL_LIMIT``.

    Path task (the observation has the path's curvature k, 1/m): the design model stays
    the linearisation about straight driving; the path's errors (e, psi against the
    tangent) take the place of (y, theta), and the operating point is moved to the turn
    the path asks for: wheel rates phi_i' = v_ref / r +- w v_ref k / r (yaw rate v_ref k,
    :meth:`~agents.base.Agent.turn_wheel_rates`), voltages V_i = V0_i + K_i (phi_i' - v_ref / r).
    The feedback acts on the deviations from that turning state, so on a constant-radius
    arc it sees what it sees on the line. What the straight-line model misses is left
    to the feedback: in a steady turn the motors carry no current for d = 0 (checked
    with ``simulate``: the wheel rates come out exact), while with the centre of mass
    d = 0.1 m ahead of the axle a k = 0.2 1/m turn at 2 m/s needs about +-0.5 A and the
    wheel rates settle 0.02 rad/s off. k is read ``curvature_lead`` m ahead of the foot
    point (default 0.05 m, half a control step at 2 m/s; 0.2 m and more turn in too
    early). On the line task (no curvature observed) none of this runs: the same
    arithmetic, bit for bit.
    """

    name = "lqr"

    SPEED_INTEGRAL_LIMIT = 0.2
    """m, bound of the speed integrator (the start from rest winds it up)."""

    def __init__(self, env: Any = None, *, weights: LQRWeights | dict | None = None,
                 integral_band: float = 0.1, curvature_lead: float = 0.05,
                 **settings: Any) -> None:
        super().__init__(env, **settings)
        self.curvature_lead = positive_number("curvature_lead", curvature_lead)
        self.weights = weights = coerce_dataclass(LQRWeights, weights, "weights")
        self.design = design(self.settings, weights)
        dt = self.settings.control_dt
        self.cross_track_integral = self.remember(Integrator(
            dt, INTEGRAL_LIMIT, positive_number("integral_band", integral_band)))
        self.speed_integral = self.remember(Integrator(dt, self.SPEED_INTEGRAL_LIMIT))

    def act_rows(self, obs: np.ndarray) -> np.ndarray:
        m = decode_rows(obs, self.settings)
        s, d = self.settings, self.design
        z = np.empty((len(obs), len(ERROR_STATES) + len(INTEGRAL_STATES)))
        curvature = curvature_ahead(m, self.curvature_lead)
        z[:, 0] = m.cross_track_error
        z[:, 1] = m.heading_error
        if curvature is None:  # line task
            z[:, 2:4] = m.wheel_rates - d.state[_RATES]
        else:  # path task: deviations from the turn the path asks for
            turn = self.turn_wheel_rates(s.v_ref, curvature)
            z[:, 2:4] = m.wheel_rates - (d.state[_RATES] + turn)
        z[:, 4:6] = m.currents - d.state[_CURRENTS]
        z[:, 6] = self.cross_track_integral.update(m.cross_track_error)
        z[:, 7] = self.speed_integral.update(m.speed - s.v_ref)
        # gain @ z summed in z's order (BLAS's order depends on the batch size)
        feedback = np.cumsum(z[:, None, :] * d.gain, axis=2)[:, :, -1]
        if curvature is None:
            return self.to_action(d.volts - feedback)
        return self.to_action(d.volts + self.feedforward_volts(turn) - feedback)
