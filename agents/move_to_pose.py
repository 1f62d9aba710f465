"""A posture controller for the parking task: the polar-coordinate law of Aicardi et al.
(1995) as in Siegwart, Nourbakhsh & Scaramuzza's *Introduction to Autonomous Mobile
Robots* (section 3.6) and PythonRobotics' ``move_to_pose``, on a wheel-rate loop with
integral action for motors whose constants are not the nominal ones.

The law, in the robot's frame (the goal ``rho`` m away at the bearing ``alpha`` from the
robot's heading, ``beta`` = the goal's heading - the robot's - alpha)::

    v = k_rho rho,   omega = k_alpha alpha + k_beta beta

is locally exponentially stable for k_rho > 0, k_beta < 0, k_alpha > k_rho, and alpha
stays in (-pi/2, pi/2] (the robot never turns its back on the goal) if also
k_alpha + 5/3 k_beta - 2/pi k_rho > 0. A goal behind the robot (|alpha| > pi/2) is
reached backwards: the same law for the robot's rear (alpha - pi), v < 0.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from agents.base import Agent, RowArray, decode_rows
from diffdrive_gym.tasks.parking.decoding import GoalMeasurement
from diffdrive_gym.validation import check_fields, coerce_dataclass


@dataclasses.dataclass(frozen=True)
class MoveToPoseGains:
    """Settings of :class:`MoveToPoseAgent`, tuned on the nominal robot ("wheel").

    | field | default | unit | role |
    |-------|---------|------|------|
    | ``k_rho`` | 3.0 | 1/s | forward speed per m of distance to the goal |
    | ``k_alpha`` | 8.0 | 1/s | yaw rate per rad of bearing to the goal |
    | ``k_beta`` | -3.0 | 1/s | yaw rate per rad of beta (< 0: turns onto the goal's heading) |
    | ``max_speed`` | 2.0 | m/s | speed cap (speed and yaw rate are scaled down together) |
    | ``max_yaw_rate`` | 4.0 | rad/s | yaw-rate cap (likewise) |
    | ``max_acceleration`` | 4.0 | m/s^2 | how fast the speed command may change |
    | ``align_distance`` | 0.025 | m | closer than this: align the heading in place |
    | ``k_heading`` | 2.0 | 1/s | yaw rate per rad of heading error while aligning |
    | ``reverse_hysteresis`` | 0.3 | rad | beyond pi/2 by this much: change direction |
    | ``stop_fraction`` | 0.5 | - | within this fraction of the task's tolerances: stop |
    | ``wheel_p`` | 0.2 | - | wheel-rate command per rad/s of wheel-rate error |
    | ``wheel_i`` | 2.0 | 1/s | per rad of integrated wheel-rate error |
    | ``max_wheel_correction`` | 2.0 | rad/s | bound of the wheel-rate integral term |

    The default gains satisfy the law's strong stability condition (module docstring)
    with margin: 8 - 5 - 1.9 = 1.1 > 0; a faster k_rho with this k_alpha and k_beta
    would let alpha cross pi/2.
    """

    k_rho: float = 3.0
    k_alpha: float = 8.0
    k_beta: float = -3.0
    max_speed: float = 2.0
    max_yaw_rate: float = 4.0
    max_acceleration: float = 4.0
    align_distance: float = 0.025
    k_heading: float = 2.0
    reverse_hysteresis: float = 0.3
    stop_fraction: float = 0.5
    wheel_p: float = 0.2
    wheel_i: float = 2.0
    max_wheel_correction: float = 2.0

    def __post_init__(self) -> None:
        check_fields(self, finite_only=("k_beta",))
        if self.k_beta >= 0:
            raise ValueError(f"MoveToPoseGains.k_beta must be < 0 (the law turns onto the "
                             f"goal's heading with k_beta < 0), got {self.k_beta!r}")
        if self.k_alpha <= self.k_rho:
            raise ValueError(f"MoveToPoseGains.k_alpha must be > k_rho ({self.k_rho!r}) for "
                             f"the law to be stable, got {self.k_alpha!r}")
        if self.stop_fraction >= 1:
            raise ValueError(f"MoveToPoseGains.stop_fraction must be in (0, 1), got "
                             f"{self.stop_fraction!r}")


def wrap(angle: np.ndarray) -> np.ndarray:
    """Angles (rad) wrapped to [-pi, pi)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


class MoveToPoseAgent(Agent):
    """The polar-coordinate posture law on a wheel-rate PI loop, for the parking task.

    Per step, from the decoded observation (the goal in the robot's frame: ahead f, to the
    left l, its heading relative to the robot's psi; the measured wheel rates; SI units)::

        rho = hypot(f, l), alpha = atan2(l, f), beta = psi - alpha   (direction d = +1)
        backwards (d = -1): alpha -> alpha - pi, the same law for the robot's rear
        v = d k_rho rho,   omega = k_alpha alpha + k_beta beta
        aligning (rho < align_distance):  v = k_rho f,  omega = k_heading psi
        parked (rho and |psi| within stop_fraction of the tolerances):  v = omega = 0
        caps           v, omega scaled down together (the same path, slower)
        acceleration   v moves from the last command by at most max_acceleration dt
        wheel rates    phi1* = (v + w omega) / r,  phi2* = (v - w omega) / r
        voltages       V_i = K (phi_i* + kp e_i + ki E_i),  e_i = phi_i* - phi_i,
                       E_i = int e_i dt  (nominal K; clipped, bounded by
                       max_wheel_correction / ki)

    The direction is chosen on an episode's first step (forwards if the goal lies ahead,
    |alpha| <= pi/2) and changed only when the goal falls ``reverse_hysteresis`` beyond
    pi/2 behind the current direction (e.g. an overshoot: the robot backs up rather than
    turning round). Near the goal alpha and beta are ill-conditioned (a goal 1 cm to the
    side is at alpha = pi/2), and the law would circle; closer than ``align_distance`` the
    robot instead closes the distance along its heading and turns onto the goal's
    heading (the sideways offset left is below the task's 5 cm), until it is farther than
    twice that again. Once inside ``stop_fraction`` of the task's position and heading
    tolerances it stops, and the task's speed and yaw-rate tests then pass within a step
    or two. The wheel-rate loop's integral cancels the motors' mismatch (a 10 % weaker
    motor turns 10 % slower at the nominal voltage): the law's geometry then holds for the
    true motors, and at the goal the commands, the errors and the integrals go to zero
    together.

    It acts on the env's own observation: the goal env's Dict or the flat id's array, one
    or a vector env's batch (a Dict of (n, k) arrays or (n, n_obs)), with its memory (the
    direction, the aligning flag, the last speed command, the wheel integrals) per row;
    :meth:`~agents.base.Agent.reset` forgets every row or some (``rows``: indices or a
    boolean mask).
    """

    name = "move_to_pose"
    reads = GoalMeasurement

    def __init__(self, env: Any = None, *, gains: MoveToPoseGains | dict | None = None,
                 **settings: Any) -> None:
        super().__init__(env, **settings)
        self.gains = coerce_dataclass(MoveToPoseGains, gains, "gains")
        task = self.settings.task
        self._stop_distance = self.gains.stop_fraction * task.position_tolerance
        self._stop_heading = self.gains.stop_fraction * task.heading_tolerance
        self._rows = {name: self.remember(RowArray(shape, dtype=dtype)) for name, shape, dtype in (
            ("direction", (), "float64"), ("aligning", (), "bool"), ("speed", (), "float64"),
            ("wheel_integral", (2,), "float64"), ("started", (), "bool"))}

    @property
    def _memory(self) -> dict[str, np.ndarray]:
        """The per-row memory by name (the direction, the aligning flag, the last speed
        command, the wheel integrals, whether a row has acted), each (n, ...)."""
        return {name: memory.value for name, memory in self._rows.items()}

    def act_rows(self, obs: Any) -> np.ndarray:
        """The actions for a checked batch (the decoder's ``batch``: a Dict of (n, k)
        arrays or (n, n_obs)): float32 (n, 2) in [-1, 1]."""
        m = decode_rows(obs, self.settings)
        return self.to_action(self._volts(m.goal_forward, m.goal_left, m.goal_heading,
                                          m.wheel_rates))

    def _commands(self, forward: np.ndarray, left: np.ndarray, heading: np.ndarray
                  ) -> tuple[np.ndarray, np.ndarray]:
        """The law's speed (m/s) and yaw rate (rad/s) commands per row, before the caps."""
        g, memory = self.gains, self._memory
        rho = np.hypot(forward, left)
        alpha = np.arctan2(left, forward)
        direction = memory["direction"]
        new = direction == 0
        direction[new] = np.where(np.abs(alpha[new]) <= 0.5 * math.pi, 1.0, -1.0)
        rear = wrap(alpha - math.pi)
        limit = 0.5 * math.pi + g.reverse_hysteresis
        direction[(direction > 0) & (np.abs(alpha) > limit)] = -1.0
        direction[(direction < 0) & (np.abs(rear) > limit)] = 1.0
        alpha = np.where(direction > 0, alpha, rear)
        beta = wrap(heading - alpha)
        speed = direction * g.k_rho * rho
        yaw_rate = g.k_alpha * alpha + g.k_beta * beta
        aligning = memory["aligning"]
        aligning[:] = np.where(aligning, rho < 2.0 * g.align_distance, rho < g.align_distance)
        speed = np.where(aligning, g.k_rho * forward, speed)
        yaw_rate = np.where(aligning, g.k_heading * heading, yaw_rate)
        parked = (rho <= self._stop_distance) & (np.abs(heading) <= self._stop_heading)
        return np.where(parked, 0.0, speed), np.where(parked, 0.0, yaw_rate)

    def _volts(self, forward: np.ndarray, left: np.ndarray, heading: np.ndarray,
               wheel_rates: np.ndarray) -> np.ndarray:
        """V (n, 2): the law's commands through the caps and the wheel-rate PI loop."""
        g, s, memory = self.gains, self.settings, self._memory
        speed, yaw_rate = self._commands(forward, left, heading)
        scale = np.maximum(1.0, np.maximum(np.abs(speed) / g.max_speed,
                                           np.abs(yaw_rate) / g.max_yaw_rate))
        speed, yaw_rate = speed / scale, yaw_rate / scale
        step = g.max_acceleration * s.control_dt
        speed = memory["speed"] + np.clip(speed - memory["speed"], -step, step)
        memory["speed"][:] = speed
        half_track = s.params.w * yaw_rate
        target = np.stack([speed + half_track, speed - half_track], axis=1) / s.params.r
        error = target - wheel_rates
        integral = memory["wheel_integral"]
        bound = g.max_wheel_correction / g.wheel_i
        started = memory["started"][:, None]
        integral[:] = np.where(started, np.clip(integral + error * s.control_dt, -bound, bound),
                               integral)
        memory["started"][:] = True
        return self.feedforward_volts(target + g.wheel_p * error + g.wheel_i * integral)
