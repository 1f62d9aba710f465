"""PID line/path follower: a lateral/heading loop with integral action, a speed PI loop and,
on the path task, curvature feed-forward."""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from agents.base import Agent, Integrator, curvature_ahead, decode_rows
from diffdrive_gym.engine.terms import column_pairs
from diffdrive_gym.tasks.tracking.task import INTEGRAL_LIMIT
from diffdrive_gym.validation import check_fields, coerce_dataclass


@dataclasses.dataclass(frozen=True)
class PIDGains:
    """Gains of :class:`PIDAgent`, tuned on the nominal robot (K1 = K2 = 1, "wheel").

    | gain | default | unit | role |
    |------|---------|------|------|
    | ``lateral_p`` | 12.0 | 1/s^2 | lateral acceleration per m of cross-track error e |
    | ``lateral_d`` | 6.0 | 1/s | per m/s of e' = v_ref sin(psi) (heading error psi) |
    | ``lateral_i`` | 8.0 | 1/s^3 | per m s of the integral of e (own integrator) |
    | ``integral_band`` | 0.1 | m | e is integrated only while abs(e) <= this |
    | ``max_heading`` | 0.7 | rad | the heading the lateral loop may ask for |
    | ``speed_p`` | 0.5 | - | forward-speed command per m/s of speed error |
    | ``speed_i`` | 5.0 | 1/s | per m of integrated speed error (own integrator) |
    | ``max_speed_correction`` | 0.25 | of v_ref | anti-windup bound of the speed I-term |
    | ``curvature_lead`` | 0.05 | m | path task: feed-forward reads the curvature this far ahead |

    The lateral loop is a PID on e with the derivative measured, not differenced:
    e' = v sin(psi). On the linearised kinematics (e'' = v_ref * yaw rate) it places a
    triple pole at s = -2 1/s: s^3 + d s^2 + p s + i = (s + 2)^3. Written as a cascade,
    the P and I terms set a heading reference sin(psi_ref) = -(p e + i int e) / (d v_ref),
    bounded by ``max_heading`` so large offsets are approached at a fixed angle, and the
    D gain turns the heading error into a yaw-rate command.

    The integral is taken only near the line (``integral_band``): integrating the
    transient of a 0.5 m start would overshoot the line by about a quarter of the
    offset; conditional integration cuts that to a few cm and halves the settling time,
    while still cancelling the yaw-rate bias of mismatched motors (without it, a
    K2 = 0.9 motor would leave a steady error of about 3 cm, well inside the band).

    The mapping to voltages assumes the wheels follow their commanded rates within a
    control step, true for the default "wheel" hub-force law (wheel-speed time constant
    0.03 s). With the post's "post" law (0.5 s and 1.4 s) these gains do not settle
    (about 0.5 m RMS error, no termination); the LQR, designed from the model, does.
    """

    lateral_p: float = 12.0
    lateral_d: float = 6.0
    lateral_i: float = 8.0
    integral_band: float = 0.1
    max_heading: float = 0.7
    speed_p: float = 0.5
    speed_i: float = 5.0
    max_speed_correction: float = 0.25
    curvature_lead: float = 0.05

    def __post_init__(self) -> None:
        check_fields(self)
        if self.max_heading >= math.pi / 2:
            raise ValueError(
                f"PIDGains.max_heading must be in (0, pi/2) rad, got {self.max_heading!r}"
            )


class PIDAgent(Agent):
    """Lateral/heading PID plus forward-speed PI, mapped to the two motor voltages.

    Per step (units SI, decoded from the observation; see :class:`PIDGains`):

        sin(psi_ref) = clip(-(p e + i E) / (d v_ref), +-sin(max_heading))
        yaw-rate command  w = d (sin(psi_ref) - sin(psi))
        speed command     u = v_ref - kp (v - v_ref) - ki Z,   Z = int (v - v_ref) dt
        wheel rates       phi1' = (u + w_half w) / r,  phi2' = (u - w_half w) / r
        voltages          V_i = K_i phi_i'  (nominal K_i: the steady state, no current)

    where w_half is half the wheel base, E = int e dt the agent's cross-track integral
    (taken only while abs(e) <= ``integral_band``, clipped like the env's, obs 11, to
    +-2 m s; it cancels the yaw-rate bias of mismatched motors) and Z its speed integral
    (cancels the speed bias; bounded so that ki Z <= ``max_speed_correction`` v_ref).
    Both are reset by :meth:`~agents.base.Agent.reset`, one per row of a batch. The
    voltages are clipped to +-v_max.

    On the path task (whose observation has the path's curvature) the yaw-rate command
    gains the feed-forward v_ref k, k the curvature ``curvature_lead`` m ahead of the
    robot's foot point (interpolated in the preview; 0.05 m, half a control step at
    2 m/s: on the path evaluation set 0.01 to 0.1 m do about equally well, 0.2 m and
    more turn in too early), and the errors e, psi are the path's. On the line task (no
    curvature observed) nothing is added: the same arithmetic as before, bit for bit.
    """

    name = "pid"

    def __init__(self, env: Any = None, *, gains: PIDGains | dict | None = None,
                 **settings: Any) -> None:
        super().__init__(env, **settings)
        self.gains = gains = coerce_dataclass(PIDGains, gains, "gains")
        dt = self.settings.control_dt
        self.cross_track_integral = self.remember(
            Integrator(dt, INTEGRAL_LIMIT, gains.integral_band))
        self.speed_integral = self.remember(Integrator(
            dt, gains.max_speed_correction * self.settings.v_ref / gains.speed_i))

    def act_rows(self, obs: np.ndarray) -> np.ndarray:
        m = decode_rows(obs, self.settings)
        g, s = self.gains, self.settings
        v_ref = s.v_ref
        # Lateral loop: heading reference from P + I, yaw rate from the heading error.
        integral = self.cross_track_integral.update(m.cross_track_error)
        limit = math.sin(g.max_heading)
        demand = -(g.lateral_p * m.cross_track_error + g.lateral_i * integral) \
            / (g.lateral_d * v_ref)
        yaw_rate = g.lateral_d * (np.minimum(np.maximum(demand, -limit), limit)
                                 - np.sin(m.heading_error))
        curvature = curvature_ahead(m, g.curvature_lead)
        if curvature is not None:  # path task: the turn the path itself asks for
            yaw_rate = yaw_rate + v_ref * curvature
        # Speed loop.
        speed_error = m.speed - v_ref
        speed_integral = self.speed_integral.update(speed_error)
        speed = v_ref - g.speed_p * speed_error - g.speed_i * speed_integral
        # Unicycle -> wheel rates: v = r (phi1' + phi2') / 2, yaw rate = r (phi1' - phi2') / 2w.
        half_track = s.params.w * yaw_rate
        rates = column_pairs(speed + half_track, speed - half_track) / s.params.r
        return self.to_action(self.feedforward_volts(rates))
