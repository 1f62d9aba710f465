"""The line-tracking task: its settings, observation layout and reward, in one place.

Both the single env and the vector env read the task from :class:`LineTask`; the compiled
step kernel (``envs/kernels.py``) receives it packed by :meth:`LineTask.to_array`.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from diffdrive_gym.validation import finite_number, positive_number

OBSERVATION_NAMES: tuple[str, ...] = (
    "cross_track_error",  # e / 0.5 m, signed, positive = left of the line
    "sin_heading_error",  # sin(theta - line heading)
    "cos_heading_error",  # cos(theta - line heading)
    "speed_error",  # (v - v_ref) / v_ref, v = forward speed of Cw
    "yaw_rate",  # theta' / (1 rad/s)
    "wheel_rate_1",  # phi1' / (v_ref / r)  (encoders)
    "wheel_rate_2",  # phi2' / (v_ref / r)
    "current_1",  # i1 / 100 A
    "current_2",  # i2 / 100 A
    "previous_action_1",  # last applied (clipped) action, in [-1, 1]
    "previous_action_2",
    "cross_track_integral",  # integral of e dt / 1 m s, kept by the env, |.| <= 2 m s
)
OBSERVATION_BOUND = 10.0
"""Every observation component is clipped to [-10, 10]; in normal driving |.| < ~2."""

CROSS_TRACK_SCALE = 0.5  # m
CURRENT_SCALE = 100.0  # A
YAW_RATE_SCALE = 1.0  # rad/s
INTEGRAL_SCALE = 1.0  # m s
INTEGRAL_LIMIT = 2.0  # m s, anti-windup bound of the cross-track integral

# Reward shape (see LineTrackingEnv's docstring for the formula).
TRACK_LENGTH = 0.05  # m, r_track = exp(-|e| / 0.05)
SPEED_WIDTH = 0.25  # of v_ref, r_speed = exp(-((v - v_ref) / (0.25 v_ref))^2)
TRACK_WEIGHT = 0.7
HEADING_WEIGHT = 0.3
EFFORT_WEIGHT = 0.1

# Reasons an episode terminates (info["termination_reason"]).
RUNNING, OFF_LINE, HEADING, NON_FINITE = 0, 1, 2, 3
TERMINATION_REASONS = ("", "cross_track_error", "heading_error", "non_finite_state")


@dataclasses.dataclass(frozen=True)
class LineTask:
    """What the robot is asked to do, and how episodes start and end.

    Attributes:
        control_dt: s, control period (the RK4 substeps run inside it).
        v_max: V, voltage at action +-1.
        v_ref: m/s, target forward speed along the line.
        line_point: m, a point (x, y) on the line.
        line_heading: rad, direction of travel along the line (0 = +x).
        motor_constant_range: (lo, hi), K1 and K2 drawn independently uniform per episode.
        start_offset: m, start across the line uniform in +-start_offset.
        start_heading: rad, start heading error uniform in +-start_heading.
        max_cross_track: m, terminate beyond this |cross-track error|.
        max_heading_error: rad, terminate beyond this |heading error|.
    """

    control_dt: float = 0.05
    v_max: float = 24.0
    v_ref: float = 2.0
    line_point: tuple[float, float] = (0.0, 0.0)
    line_heading: float = 0.0
    motor_constant_range: tuple[float, float] = (0.95, 1.05)
    start_offset: float = 0.5
    start_heading: float = 0.3
    max_cross_track: float = 2.0
    max_heading_error: float = math.pi / 2

    def __post_init__(self) -> None:
        for name in ("control_dt", "v_max", "v_ref", "max_cross_track", "max_heading_error"):
            object.__setattr__(self, name, positive_number(name, getattr(self, name)))
        for name in ("start_offset", "start_heading"):
            value = finite_number(name, getattr(self, name))
            if value < 0:
                raise ValueError(f"{name} must be >= 0, got {value!r}")
            object.__setattr__(self, name, value)
        object.__setattr__(self, "line_heading", finite_number("line_heading", self.line_heading))
        point = tuple(self.line_point)
        if len(point) != 2:
            raise ValueError(f"line_point must be (x, y), got {self.line_point!r}")
        object.__setattr__(self, "line_point", tuple(finite_number("line_point", c) for c in point))
        bounds = tuple(self.motor_constant_range)
        if len(bounds) != 2:
            raise ValueError(
                f"motor_constant_range must be (lo, hi), got {self.motor_constant_range!r}"
            )
        lo, hi = (positive_number("motor_constant_range", b) for b in bounds)
        if lo > hi:
            raise ValueError(f"motor_constant_range must have lo <= hi, got {bounds!r}")
        object.__setattr__(self, "motor_constant_range", (lo, hi))
        if self.start_offset >= self.max_cross_track:
            raise ValueError(
                f"start_offset must be < max_cross_track={self.max_cross_track}, "
                f"got {self.start_offset!r}"
            )
        if self.start_heading >= self.max_heading_error:
            raise ValueError(
                f"start_heading must be < max_heading_error={self.max_heading_error}, "
                f"got {self.start_heading!r}"
            )

    def to_array(self) -> np.ndarray:
        """Everything the step kernel needs, float64, in ``TASK_ARRAY_FIELDS`` order."""
        values = {
            "control_dt": self.control_dt, "v_max": self.v_max, "v_ref": self.v_ref,
            "line_x": self.line_point[0], "line_y": self.line_point[1],
            "line_heading": self.line_heading, "max_cross_track": self.max_cross_track,
            "max_heading_error": self.max_heading_error, "integral_limit": INTEGRAL_LIMIT,
            "cross_track_scale": CROSS_TRACK_SCALE, "current_scale": CURRENT_SCALE,
            "yaw_rate_scale": YAW_RATE_SCALE, "integral_scale": INTEGRAL_SCALE,
            "observation_bound": OBSERVATION_BOUND, "track_length": TRACK_LENGTH,
            "speed_width": SPEED_WIDTH, "track_weight": TRACK_WEIGHT,
            "heading_weight": HEADING_WEIGHT, "effort_weight": EFFORT_WEIGHT,
        }
        return np.array([values[name] for name in TASK_ARRAY_FIELDS], dtype=np.float64)


TASK_ARRAY_FIELDS: tuple[str, ...] = (
    "control_dt", "v_max", "v_ref", "line_x", "line_y", "line_heading", "max_cross_track",
    "max_heading_error", "integral_limit", "cross_track_scale", "current_scale",
    "yaw_rate_scale", "integral_scale", "observation_bound", "track_length", "speed_width",
    "track_weight", "heading_weight", "effort_weight",
)
"""The step kernel reads task[k] for field k of this tuple (``envs/kernels.py``)."""
