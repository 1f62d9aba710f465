"""What every agent shares: the env it runs in, decoding observations, encoding actions.

An agent sees only the single env's observation (12 float32, ``OBSERVATION_NAMES``
order) and returns the action (2 float32 in [-1, 1], the voltages as fractions of
``v_max``). It knows the env's settings and the *nominal* robot (``params``, K1 = K2 = 1
by default), never the episode's true motor constants.
"""

from __future__ import annotations

import abc
import dataclasses
import math
from typing import Any

import numpy as np

from diffdrive_gym.envs.task import (
    CROSS_TRACK_SCALE,
    CURRENT_SCALE,
    INTEGRAL_SCALE,
    OBSERVATION_NAMES,
    YAW_RATE_SCALE,
)
from diffdrive_gym.layout import check_hub_force
from diffdrive_gym.params import RobotParams
from diffdrive_gym.validation import positive_number

N_OBSERVATIONS = len(OBSERVATION_NAMES)
_INDEX = {name: k for k, name in enumerate(OBSERVATION_NAMES)}


@dataclasses.dataclass(frozen=True)
class EnvSettings:
    """The env an agent runs in (the env's constructor defaults).

    Attributes:
        v_ref: m/s, target forward speed.
        v_max: V, voltage at action +-1.
        control_dt: s, control period.
        params: the nominal robot (K1 = K2 = 1 unless told otherwise).
        hub_force: "wheel" or "seed".
    """

    v_ref: float = 2.0
    v_max: float = 24.0
    control_dt: float = 0.05
    params: RobotParams = dataclasses.field(default_factory=RobotParams)
    hub_force: str = "wheel"

    def __post_init__(self) -> None:
        for name in ("v_ref", "v_max", "control_dt"):
            object.__setattr__(self, name, positive_number(name, getattr(self, name)))
        object.__setattr__(self, "params", RobotParams.coerce(self.params))
        check_hub_force(self.hub_force)

    @property
    def wheel_rate(self) -> float:
        """rad/s, the wheel rate that drives at v_ref (v = r phi')."""
        return self.v_ref / self.params.r


@dataclasses.dataclass(frozen=True)
class Measurement:
    """An observation decoded into SI units.

    Attributes:
        cross_track_error: m, left of the line > 0.
        heading_error: rad, in (-pi, pi].
        speed: m/s, forward speed of the wheel-base centre.
        yaw_rate: rad/s.
        wheel_rates: (2,) rad/s, phi1', phi2'.
        currents: (2,) A, i1, i2.
        previous_action: (2,) the last applied action, in [-1, 1].
        cross_track_integral: m s, the env's integral of the cross-track error.
    """

    cross_track_error: float
    heading_error: float
    speed: float
    yaw_rate: float
    wheel_rates: np.ndarray
    currents: np.ndarray
    previous_action: np.ndarray
    cross_track_integral: float


def check_observation(obs: Any) -> np.ndarray:
    """``obs`` as float64 (12,), or ValueError if it has another shape or is not finite."""
    try:
        array = np.asarray(obs, dtype=np.float64)
    except (TypeError, ValueError):
        array = np.full(N_OBSERVATIONS + 1, np.nan)
    if array.shape != (N_OBSERVATIONS,) or not np.all(np.isfinite(array)):
        raise ValueError(
            f"obs must be the single env's observation, {N_OBSERVATIONS} finite numbers, "
            f"got {obs!r}"
        )
    return array


def decode(obs: Any, settings: EnvSettings) -> Measurement:
    """Undo the env's observation scaling (``diffdrive_gym.envs.task``)."""
    o = check_observation(obs)
    rate_scale = settings.wheel_rate
    pair = [_INDEX["wheel_rate_1"], _INDEX["wheel_rate_2"]]
    return Measurement(
        cross_track_error=o[_INDEX["cross_track_error"]] * CROSS_TRACK_SCALE,
        heading_error=math.atan2(o[_INDEX["sin_heading_error"]],
                                 o[_INDEX["cos_heading_error"]]),
        speed=(1.0 + o[_INDEX["speed_error"]]) * settings.v_ref,
        yaw_rate=o[_INDEX["yaw_rate"]] * YAW_RATE_SCALE,
        wheel_rates=o[pair] * rate_scale,
        currents=o[[_INDEX["current_1"], _INDEX["current_2"]]] * CURRENT_SCALE,
        previous_action=o[[_INDEX["previous_action_1"], _INDEX["previous_action_2"]]],
        cross_track_integral=o[_INDEX["cross_track_integral"]] * INTEGRAL_SCALE,
    )


class Integrator:
    """A clamped integral of a measured signal, int x dt, for the agents' integral action.

    Updated the way the env keeps its cross-track integral: after each step, i.e. not on
    the first ``update`` after :meth:`reset` (the observation of the reset state). The
    signal is integrated only while |x| <= ``band`` (conditional integration, an
    anti-windup: large transients, such as a start 0.5 m off the line, do not wind it
    up) and the integral is clipped to +-``limit``.
    """

    def __init__(self, dt: float, limit: float, band: float = math.inf) -> None:
        self.dt = positive_number("dt", dt)
        self.limit = positive_number("limit", limit)
        if not (isinstance(band, (int, float)) and band > 0):
            raise ValueError(f"band must be a number > 0 (or inf), got {band!r}")
        self.band = float(band)
        self.reset()

    def reset(self) -> None:
        self.value = 0.0
        self._started = False

    def update(self, x: float) -> float:
        """Add x * dt (if |x| <= band and this is not the first call); the integral."""
        if self._started and abs(x) <= self.band:
            self.value = min(max(self.value + x * self.dt, -self.limit), self.limit)
        self._started = True
        return self.value


class Agent(abc.ABC):
    """A controller for ``DiffDriveLine-v0``: ``reset()`` per episode, ``act(obs)`` per step.

    Constructor keywords describe the env (defaults are the env's): ``v_ref`` m/s,
    ``v_max`` V, ``control_dt`` s, ``params`` (nominal RobotParams or dict of its fields),
    ``hub_force`` ("wheel" or "seed").
    """

    name: str = "agent"

    def __init__(
        self,
        v_ref: float = 2.0,
        v_max: float = 24.0,
        control_dt: float = 0.05,
        params: RobotParams | dict | None = None,
        hub_force: str = "wheel",
    ) -> None:
        self.settings = EnvSettings(v_ref, v_max, control_dt, RobotParams.coerce(params),
                                    hub_force)

    @abc.abstractmethod
    def reset(self) -> None:
        """Forget the previous episode (integrators, memory). Call after ``env.reset``."""

    @abc.abstractmethod
    def act(self, obs: np.ndarray) -> np.ndarray:
        """The action for the single env's observation ``obs`` (12,): float32 (2,) in [-1, 1]."""

    def feedforward_volts(self, wheel_rates: np.ndarray) -> np.ndarray:
        """V (2,), the steady-state voltages V_i = K_i phi_i' of the nominal motors.

        In steady straight driving the motors carry no current (no friction in the
        model), so the back-EMF K phi' is all the voltage.
        """
        p = self.settings.params
        return np.array([p.K1, p.K2]) * np.asarray(wheel_rates, dtype=np.float64)

    def to_action(self, volts: np.ndarray) -> np.ndarray:
        """Voltages (2,) V as the env's action: float32 (2,), V / v_max clipped to [-1, 1]."""
        action = np.asarray(volts, dtype=np.float64) / self.settings.v_max
        return np.clip(action, -1.0, 1.0).astype(np.float32)
