"""Pure pursuit on the path ahead as the observation describes it.

A pure-pursuit tracker on a real robot knows the path (a map, a list of waypoints) and its
own pose. Here the agent sees only the observation, so it rebuilds the stretch of path
ahead from what the observation gives, in the path's local frame at the robot's foot
point: the cross-track error e (the robot is at (0, e)), the heading error psi (its
heading relative to the tangent) and the curvature preview k(s) at s = 0, 1, 2 and 4 m
ahead (linear in between, held beyond the last point; on the line task k = 0, a straight
path). Integrating k(s) gives the path's points; the look-ahead point is where the path
is ``lookahead`` m from the robot, and the arc through it tangent to the robot's heading
sets the yaw rate (PythonRobotics' ``pure_pursuit``). The reconstruction is exact for
arcs and straights and within a few mm over 2 m for the clothoid ramps of the random
paths (the preview is piecewise linear where the path's curvature is).
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from agents.base import (
    Agent,
    Integrator,
    RowArray,
    curvature_preview,
    decode_rows,
    interp_rows,
)
from diffdrive_gym.engine.terms import column_pairs
from diffdrive_gym.validation import check_fields, coerce_dataclass


@dataclasses.dataclass(frozen=True)
class PurePursuitGains:
    """Settings of :class:`PurePursuitAgent`.

    | field | default | unit | role |
    |-------|---------|------|------|
    | ``lookahead`` | 0.4 | m | distance from the robot to the look-ahead point (0.2 s at 2 m/s) |
    | ``step`` | 0.05 | m | arc-length step of the local path reconstruction |
    | ``yaw_rate_i`` | 4.0 | 1/s | integral gain on the yaw-rate error (motor mismatch) |
    | ``max_yaw_correction`` | 1.0 | rad/s | bound of the yaw-rate integral term |
    | ``speed_p`` | 0.5 | - | forward-speed command per m/s of speed error (as PID) |
    | ``speed_i`` | 5.0 | 1/s | per m of integrated speed error (as PID) |
    | ``max_speed_correction`` | 0.25 | of v_ref | bound of the speed I-term (as PID) |
    """

    lookahead: float = 0.4
    step: float = 0.05
    yaw_rate_i: float = 4.0
    max_yaw_correction: float = 1.0
    speed_p: float = 0.5
    speed_i: float = 5.0
    max_speed_correction: float = 0.25

    def __post_init__(self) -> None:
        check_fields(self)
        if self.step > 0.5 * self.lookahead:
            raise ValueError(f"PurePursuitGains.step must be <= lookahead / 2 m, got "
                             f"{self.step!r} with lookahead={self.lookahead!r}")


def path_points(length: Any, step: float) -> np.ndarray | int:
    """How many points (int, or int64 (n,) for lengths (n,)) :func:`local_path` samples to
    reach ``length`` m ahead at ``step`` m: ceil(length / step) + 1, at least 2."""
    count = np.maximum(2, np.ceil(np.asarray(length) / step).astype(np.int64) + 1)
    return int(count) if count.ndim == 0 else count


def local_path(distances: np.ndarray, curvatures: np.ndarray, length: Any,
               step: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Points (s m, x m, y m) of the path from its foot point to ``length`` m ahead, in
    the frame with the foot point at the origin and the tangent along +x.

    The curvature is ``curvatures`` at ``distances`` (1/m at m), linear in between and
    held beyond the ends; headings and positions are integrated with the trapezoid rule
    (heading exact for piecewise-linear curvature; positions to O(step^2)). For a batch,
    ``curvatures`` (n, k) and ``length`` (n,): s (m,) and x, y (n, m) reach the longest
    length; row j's first :func:`path_points` (length[j], step) points are its own path
    (the same numbers as for that row alone).
    """
    s = np.arange(int(np.max(path_points(length, step)))) * step
    k = interp_rows(s, distances, curvatures)

    def trapezoid(values: np.ndarray) -> np.ndarray:
        steps = np.cumsum(0.5 * step * (values[..., 1:] + values[..., :-1]), axis=-1)
        return np.concatenate([np.zeros((*values.shape[:-1], 1)), steps], axis=-1)

    heading = trapezoid(k)
    return s, trapezoid(np.cos(heading)), trapezoid(np.sin(heading))


def pursuit_curvature(x: np.ndarray, y: np.ndarray, cross_track: Any, heading: Any,
                      lookahead: float, count: Any = None) -> Any:
    """1/m, the curvature of the arc from the robot (at (0, cross_track) m, heading rad
    against +x) through the look-ahead point, tangent to the robot's heading.

    The look-ahead point is the first path point (x, y) at ``lookahead`` m from the
    robot, interpolated linearly between samples; if the robot is farther than that from
    the path's start point, the path point ``lookahead`` m along it is used instead.
    One path (m,) and a float, or a batch: x, y (n, m), cross_track and heading (n,),
    ``count`` (n,) the points of each row's path (default all m); returns (n,).
    """
    single = np.ndim(x) == 1
    x, y = np.atleast_2d(x), np.atleast_2d(y)
    e = np.atleast_1d(np.asarray(cross_track, dtype=np.float64))
    heading = np.atleast_1d(np.asarray(heading, dtype=np.float64))
    n, m = x.shape
    count = np.full(n, m) if count is None else np.atleast_1d(count)
    rows = np.arange(n)
    valid = np.arange(m) < count[:, None]
    distance = np.hypot(x, y - e[:, None])
    beyond = valid & (distance >= lookahead)
    first = np.argmax(beyond, axis=1)
    found = beyond[rows, first]
    # farther than lookahead from the path: aim at the point lookahead along it
    arc = np.concatenate([np.zeros((n, 1)),
                          np.cumsum(np.hypot(np.diff(x), np.diff(y)), axis=1)], axis=1)
    along = valid & (arc >= lookahead)
    reached = np.where(along.any(axis=1), np.argmax(along, axis=1), count)
    j = np.where(~found, count - 1,  # the reconstruction is too short: take its end
                 np.where(first == 0, np.minimum(reached, count - 1), first))
    between = found & (first > 0)
    previous = np.maximum(j - 1, 0)
    d0, d1 = distance[rows, previous], distance[rows, j]
    with np.errstate(divide="ignore", invalid="ignore"):
        f = np.where(between & (d1 > d0), (d1 - lookahead) / (d1 - d0), 0.0)
    xj, yj = x[rows, j], y[rows, j]
    tx = np.where(f != 0, xj - f * (xj - x[rows, previous]), xj)
    ty = np.where(f != 0, yj - f * (yj - y[rows, previous]), yj)
    dx, dy = tx, ty - e
    c, s = np.cos(heading), np.sin(heading)
    lateral = -s * dx + c * dy  # the target's offset to the robot's left
    kappa = 2.0 * lateral / np.maximum(dx * dx + dy * dy, 1e-9)
    return float(kappa[0]) if single else kappa


class PurePursuitAgent(Agent):
    """Pure pursuit on the local path rebuilt from the observation, plus a speed PI loop.

    Per step (units SI; see ``PurePursuitGains`` and the module docstring)::

        path ahead     (x, y)(s) from k(s) of the preview (straight on the line task)
        curvature      kappa = 2 l / L^2, l the look-ahead point's offset to the left
                       of the robot's heading, L = ``lookahead``
        yaw rate       w = v_ref kappa + ki Y,  Y = int (w_prev - yaw rate) dt
        speed command  u = v_ref - kp (v - v_ref) - ki Z   (as agents.pid.PIDAgent)
        wheel rates    phi1' = (u + w_half w) / r,  phi2' = (u - w_half w) / r
        voltages       V_i = K_i phi_i'  (nominal K_i)

    Pure pursuit alone has no integral action: with mismatched motors the wheels turn at
    rates other than the commanded ones and the robot would settle off the path. The
    yaw-rate integral Y compares the previous step's pursuit command w_prev with the yaw
    rate measured from the wheel encoders (the observation's yaw rate) and cancels that
    bias (bounded by ``max_yaw_correction``). Works on both tasks: the line is a path of
    zero curvature.
    """

    name = "pure_pursuit"

    def __init__(self, env: Any = None, *, gains: PurePursuitGains | dict | None = None,
                 **settings: Any) -> None:
        super().__init__(env, **settings)
        self.gains = gains = coerce_dataclass(PurePursuitGains, gains, "gains")
        dt = self.settings.control_dt
        self.yaw_integral = self.remember(
            Integrator(dt, gains.max_yaw_correction / gains.yaw_rate_i))
        self.speed_integral = self.remember(Integrator(
            dt, gains.max_speed_correction * self.settings.v_ref / gains.speed_i))
        self._straight = (np.array([0.0]), np.array([0.0]))
        self._previous_yaw_rate = self.remember(RowArray())

    def act_rows(self, obs: np.ndarray) -> np.ndarray:
        m = decode_rows(obs, self.settings)
        g, s = self.gains, self.settings
        v_ref = s.v_ref
        distances, curvatures = curvature_preview(m) or self._straight
        length = g.lookahead + np.abs(m.cross_track_error) + g.step
        _, x, y = local_path(distances, np.broadcast_to(curvatures, (len(obs),
                                                                     len(distances))),
                             length, g.step)
        kappa = pursuit_curvature(x, y, m.cross_track_error, m.heading_error, g.lookahead,
                                  path_points(length, g.step))
        pursuit = v_ref * kappa
        correction = g.yaw_rate_i * self.yaw_integral.update(self._previous_yaw_rate.value
                                                             - m.yaw_rate)
        self._previous_yaw_rate.value = pursuit
        yaw_rate = pursuit + correction
        speed_error = m.speed - v_ref
        speed = v_ref - g.speed_p * speed_error - g.speed_i * self.speed_integral.update(
            speed_error)
        half_track = s.params.w * yaw_rate
        rates = column_pairs(speed + half_track, speed - half_track) / s.params.r
        return self.to_action(self.feedforward_volts(rates))
