"""Tasks: what the robot is asked to do, made of named parts.

A task is a frozen dataclass of settings whose methods name its parts: the reference
geometry (:mod:`~diffdrive_gym.engine.reference`), the observation, reward and termination
terms (:mod:`~diffdrive_gym.engine.terms`; the kernels in
:mod:`~diffdrive_gym.tasks.tracking.terms`) and how episodes start. :class:`TrackingTask`
holds what every tracking task shares (speeds, motor mismatch, start spread, limits,
reward weights); :class:`~diffdrive_gym.tasks.line.task.LineTask` adds the straight line.
A new task is a subclass that names its reference and, if it needs them, more terms
(``tasks/path/task.py``); a new term can also be added to any task without subclassing,
through ``extra_observations``, ``extra_rewards`` and ``extra_terminations``.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any, ClassVar

import numpy as np

from diffdrive_gym.engine.reference import Reference
from diffdrive_gym.engine.slots import N_SETTINGS, SETTING_NAMES
from diffdrive_gym.engine.terms import (
    OBSERVATION_BOUND,
    ObservationTerm,
    RewardTerm,
    TerminationTerm,
    relative_speed,
    scaled,
    unscaled,
    wheel_rate,
)
from diffdrive_gym.simulation.layout import PARAMETER_NAMES
from diffdrive_gym.simulation.params import RobotParams
from diffdrive_gym.tasks.tracking import terms
from diffdrive_gym.validation import (
    FrozenMapping,
    finite_number,
    finite_vector,
    nonnegative_integer,
    positive_number,
)

INTEGRAL_LIMIT = 2.0
"""m s, anti-windup bound of the env's cross-track integral."""
CROSS_TRACK_SCALE = 0.5  # m
CURRENT_SCALE = 100.0  # A
YAW_RATE_SCALE = 1.0  # rad/s
INTEGRAL_SCALE = 1.0  # m s
TRACK_LENGTH = 0.05  # m, r_track = exp(-|e| / 0.05)
APPROACH_LENGTH = 0.5  # m, r_approach = exp(-|e| / 0.5) when approach_weight > 0
SPEED_WIDTH = 0.25  # of v_ref, r_speed = exp(-((v - v_ref) / (0.25 v_ref))^2)

NONE, NON_FINITE_NAME = "none", "non_finite_state"

NOISE_QUANTITIES = ("cross_track_error", "heading_error", "wheel_rates", "currents")
"""What the robot measures, as ``observation_noise`` names it."""
NOISE_UNITS = {"cross_track_error": "m", "heading_error": "rad", "wheel_rates": "rad/s",
               "currents": "A"}


ACTION_RATE_WEIGHT_V1 = 0.5
"""The v1 tasks' action-rate penalty weight: a policy that flips its commands by 0.34
every step (the v0 PPO's limit cycle) loses 48 % of its reward, one whose commands move
by 0.01 per step 5 %."""
ACTION_RATE_SCALE = 0.1
"""Per-step change of the action at which the action-rate penalty reaches 1 - 1/e."""

LOW_COST_ROBOT: dict[str, Any] = {
    "observation_noise": {
        "cross_track_error": 0.01,   # m: a camera or line sensor resolves about 1 cm
        "heading_error": 0.0087,     # rad: 0.5 degree, a filtered IMU / compass heading
        "wheel_rates": 0.13,         # rad/s: 1 % of the 13.3 rad/s cruise rate (v_ref / r),
                                     # what a 1024-count encoder resolves over 50 ms
        "currents": 1.0,             # A: about 1 % of a +-100 A hall-effect current sensor
    },
    "action_delay": (0, 1),          # control steps: a command may wait one 50 ms cycle
    "param_ranges": {
        "m_b": (40.0, 60.0),         # kg: +-20 % payload / battery
        "Izz": (3.5, 6.5),           # kg m^2: +-30 %, where the payload sits
        "d": (0.0, 0.1),             # m: centre of mass up to 10 cm ahead of the axle
    },
    "motor_constant_range": (0.9, 1.1),  # +-10 % motor spread (cheap motors, wear)
}
"""The ``*Randomized-v1`` settings: what a low-cost robot's sensors, bus and build give."""


class UnknownSettingError(TypeError, ValueError):
    """An argument that names no setting: a ValueError like every bad input here, and the
    TypeError Python raises for an unexpected keyword argument (clients such as TorchRL
    probe optional keyword arguments and catch that)."""


def _pair(name: str, value: Any, check=positive_number) -> tuple[float, float]:
    bounds = tuple(value) if isinstance(value, (tuple, list, np.ndarray)) else (value,)
    if len(bounds) != 2:
        raise ValueError(f"{name} must be (lo, hi), got {value!r}")
    lo, hi = (check(name, b) for b in bounds)
    if lo > hi:
        raise ValueError(f"{name} must have lo <= hi, got {value!r}")
    return lo, hi


def _terms(name: str, value: Any, cls: type) -> tuple:
    items = tuple(value)
    if not all(isinstance(item, cls) for item in items):
        raise ValueError(f"{name} must be a sequence of {cls.__name__}, got {value!r}")
    return items


@dataclasses.dataclass(frozen=True)
class TrackingTask:
    """What every tracking task shares. Lengths m, angles rad, speeds m/s, voltages V.

    Attributes:
        control_dt: s, control period (the RK4 substeps run inside it).
        v_max: V, voltage at action +-1.
        v_ref: m/s, target forward speed.
        motor_constant_range: (lo, hi), K1 and K2 drawn independently uniform per episode.
        motor_constant_bounds: (lo, hi), every K1, K2 the env may be given (reset option
            ``motor_constants``, a later ``motor_constant_range``); the RK4 substep count
            is fixed from it when the env is made. Default: the range widened to at
            least (0.9, 1.1).
        start_offset: m, start across the reference uniform in +-start_offset.
        start_heading: rad, start heading error uniform in +-start_heading.
        max_cross_track: m, terminate beyond this |cross-track error|.
        max_heading_error: rad, terminate beyond this |heading error|.
        track_weight, heading_weight: weights of the tracking and heading rewards
            (adding up to at most 1).
        track_length: m, the tracking reward's length scale, exp(-abs(e) / track_length).
        approach_weight, approach_length: a second, wide tracking reward
            exp(-abs(e) / approach_length) (m) with this weight (0: no term), which still
            rises where a sharp ``track_length`` gives none, so a policy far off the
            reference sees the way back (``track_weight + heading_weight +
            approach_weight`` <= 1).
        effort_weight: the effort penalty's weight, in [0, 1].
        action_rate_weight: the action-rate penalty's weight, in [0, 1] (0: no term).
        action_rate_scale: the per-step action change at which that penalty is 1 - 1/e.
        observation_noise: standard deviations of Gaussian sensor noise, per measured
            quantity in physical units: ``cross_track_error`` m, ``heading_error`` rad,
            ``wheel_rates`` rad/s (each encoder), ``currents`` A (each motor). Drawn per
            step from a generator per robot seeded from the env's RNG at reset; the speed,
            yaw rate and the env-kept cross-track integral are computed from the measured
            values. Rewards and terminations see the truth. Default: none.
        action_delay: control steps between a command and its application: an int k, or
            (lo, hi) drawn uniformly per episode; the first k steps of an episode apply
            zero volts. The previous-action observations report what was commanded.
        encoder_resolution: ticks per wheel revolution (0: ideal rates): the wheel rates
            are then the change of the quantised encoder counts over a control step.
        param_ranges: ``{field: (lo, hi)}`` for RobotParams fields other than K1, K2
            (those follow ``motor_constant_range``), drawn uniformly per episode around the
            nominal robot; the RK4 substeps are fixed from the worst corner.
        extra_observations, extra_rewards, extra_terminations: more terms, appended to
            the task's own.
    """

    control_dt: float = 0.05
    v_max: float = 24.0
    v_ref: float = 2.0
    motor_constant_range: tuple[float, float] = (0.95, 1.05)
    motor_constant_bounds: tuple[float, float] | None = None
    start_offset: float = 0.5
    start_heading: float = 0.3
    max_cross_track: float = 2.0
    max_heading_error: float = math.pi / 2
    track_weight: float = 0.7
    track_length: float = TRACK_LENGTH
    heading_weight: float = 0.3
    approach_weight: float = 0.0
    approach_length: float = APPROACH_LENGTH
    effort_weight: float = 0.1
    action_rate_weight: float = 0.0
    action_rate_scale: float = ACTION_RATE_SCALE
    observation_noise: Mapping[str, float] = dataclasses.field(default_factory=FrozenMapping)
    action_delay: int | tuple[int, int] = 0
    encoder_resolution: int = 0
    param_ranges: Mapping[str, tuple[float, float]] = dataclasses.field(
        default_factory=FrozenMapping)
    extra_observations: tuple[ObservationTerm, ...] = ()
    extra_rewards: tuple[RewardTerm, ...] = ()
    extra_terminations: tuple[TerminationTerm, ...] = ()

    reference: ClassVar[Reference]
    RESET_OPTIONS: ClassVar[tuple[str, ...]] = ("motor_constants", "initial_pose")
    EPISODE_SETTINGS: ClassVar[tuple[str, ...]] = (
        "motor_constant_range", "start_offset", "start_heading", "v_ref", "max_cross_track",
        "max_heading_error", "track_weight", "track_length", "heading_weight",
        "approach_weight", "approach_length", "effort_weight",
        "action_rate_weight", "action_rate_scale", "observation_noise", "encoder_resolution",
    )
    """Settings that may change between episodes (``set_attr``); the others are fixed
    when the env is made (they decide the compiled step or the substep count)."""

    def __post_init__(self) -> None:
        for name in ("control_dt", "v_max", "v_ref", "max_cross_track", "max_heading_error",
                     "track_length", "approach_length", "action_rate_scale"):
            self._set(name, positive_number(name, getattr(self, name)))
        for name in ("start_offset", "start_heading", "track_weight", "heading_weight",
                     "approach_weight", "effort_weight", "action_rate_weight"):
            value = finite_number(name, getattr(self, name))
            if value < 0:
                raise ValueError(f"{name} must be >= 0, got {value!r}")
            self._set(name, value)
        for name in ("effort_weight", "action_rate_weight"):
            if getattr(self, name) > 1:
                raise ValueError(f"{name} must be in [0, 1], got {getattr(self, name)!r}")
        if self.track_weight + self.heading_weight + self.approach_weight > 1.0:
            raise ValueError(
                "track_weight + heading_weight + approach_weight must be <= 1 (the reward "
                f"stays in [0, 1]), got {self.track_weight} + {self.heading_weight} + "
                f"{self.approach_weight}")
        lo, hi = _pair("motor_constant_range", self.motor_constant_range)
        self._set("motor_constant_range", (lo, hi))
        if self.motor_constant_bounds is None:
            self._set("motor_constant_bounds", (min(lo, 0.9), max(hi, 1.1)))
        bounds = _pair("motor_constant_bounds", self.motor_constant_bounds)
        self._set("motor_constant_bounds", bounds)
        if lo < bounds[0] or hi > bounds[1]:
            raise ValueError(
                f"motor_constant_range {(lo, hi)} must lie within motor_constant_bounds "
                f"{bounds}, which fix the RK4 substeps when the env is made; make the env "
                f"with motor_constant_bounds=({min(lo, bounds[0])}, {max(hi, bounds[1])})"
            )
        if self.start_offset >= self.max_cross_track:
            raise ValueError(f"start_offset must be < max_cross_track={self.max_cross_track}, "
                             f"got {self.start_offset!r}")
        if self.start_heading >= self.max_heading_error:
            raise ValueError(f"start_heading must be < max_heading_error="
                             f"{self.max_heading_error}, got {self.start_heading!r}")
        self._check_realism()
        self._set("extra_observations",
                  _terms("extra_observations", self.extra_observations, ObservationTerm))
        self._set("extra_rewards", _terms("extra_rewards", self.extra_rewards, RewardTerm))
        self._set("extra_terminations",
                  _terms("extra_terminations", self.extra_terminations, TerminationTerm))

    def _check_realism(self) -> None:
        noise = self.observation_noise
        if not isinstance(noise, Mapping):
            raise ValueError(f"observation_noise must be a dict {{quantity: std}}, got {noise!r}")
        unknown = sorted(map(str, set(noise) - set(NOISE_QUANTITIES)))
        if unknown:
            raise ValueError(f"observation_noise has unknown quantities {unknown}; measured "
                             f"quantities: {list(NOISE_QUANTITIES)}")
        checked = {}
        for name in NOISE_QUANTITIES:
            if name in noise:
                value = finite_number(f"observation_noise[{name!r}]", noise[name])
                if value < 0:
                    raise ValueError(f"observation_noise[{name!r}] must be >= 0 (a standard "
                                     f"deviation in {NOISE_UNITS[name]}), got {value!r}")
                checked[name] = value
        self._set("observation_noise", FrozenMapping(checked))
        delay = self.action_delay
        bounds = tuple(delay) if isinstance(delay, (tuple, list)) else (delay, delay)
        if len(bounds) != 2:
            raise ValueError(f"action_delay must be an int >= 0 or (lo, hi), got {delay!r}")
        lo, hi = (nonnegative_integer("action_delay", b) for b in bounds)
        if lo > hi:
            raise ValueError(f"action_delay must have lo <= hi, got {delay!r}")
        self._set("action_delay", lo if lo == hi and not isinstance(delay, (tuple, list))
                  else (lo, hi))
        self._set("encoder_resolution",
                  nonnegative_integer("encoder_resolution", self.encoder_resolution))
        ranges = self.param_ranges
        if not isinstance(ranges, Mapping):
            raise ValueError(f"param_ranges must be a dict {{field: (lo, hi)}}, got {ranges!r}")
        allowed = [name for name in PARAMETER_NAMES if name not in ("K1", "K2")]
        unknown = sorted(map(str, set(ranges) - set(allowed)))
        if unknown:
            raise ValueError(f"param_ranges has unknown field(s) {unknown} (K1, K2 follow "
                             f"motor_constant_range); fields: {allowed}")
        checked_ranges = {}
        for name in (n for n in PARAMETER_NAMES if n in ranges):
            lo_p, hi_p = _pair(f"param_ranges[{name!r}]", ranges[name], finite_number)
            for value in (lo_p, hi_p):
                try:
                    RobotParams(**{name: value})
                except ValueError as error:
                    raise ValueError(f"param_ranges[{name!r}] = {ranges[name]!r} admits an "
                                     f"invalid robot: {error}") from None
            checked_ranges[name] = (lo_p, hi_p)
        self._set("param_ranges", FrozenMapping(checked_ranges))

    @property
    def max_action_delay(self) -> int:
        """The longest action delay (control steps) the task may draw."""
        delay = self.action_delay
        return delay[1] if isinstance(delay, tuple) else delay

    def _set(self, name: str, value: Any) -> None:
        object.__setattr__(self, name, value)

    @classmethod
    def check_names(cls, settings: Mapping[str, Any]) -> None:
        """UnknownSettingError (a TypeError and a ValueError) for a name that is no field."""
        fields = [f.name for f in dataclasses.fields(cls)]
        unknown = sorted(set(settings) - set(fields))
        if unknown:
            raise UnknownSettingError(
                f"got an unexpected keyword argument {unknown[0]!r}: not a setting of "
                f"{cls.__name__} (unknown: {unknown}); settings: {fields}")

    def replace(self, **changes: Any) -> TrackingTask:
        """A copy with some settings changed (validated again); unknown names raise."""
        self.check_names(changes)
        return dataclasses.replace(self, **changes)

    # The parts ---------------------------------------------------------------------------

    def observation_terms(self) -> tuple[ObservationTerm, ...]:
        """The observation, one term per component, in order: the task's own terms, then
        ``extra_observations``."""
        return (*self.own_observation_terms(), *self.extra_observations)

    def own_observation_terms(self) -> tuple[ObservationTerm, ...]:
        """The task's own observation terms (subclasses extend these)."""
        return (
            ObservationTerm("cross_track_error", terms.cross_track_error,
                            {"scale": CROSS_TRACK_SCALE}, "e / 0.5 m", scaled),
            ObservationTerm("sin_heading_error", terms.sin_heading_error, {}, "sin psi"),
            ObservationTerm("cos_heading_error", terms.cos_heading_error, {}, "cos psi"),
            ObservationTerm("speed_error", terms.speed_error, {}, "(v - v_ref) / v_ref",
                            relative_speed),
            ObservationTerm("yaw_rate", terms.yaw_rate, {"scale": YAW_RATE_SCALE},
                            "theta' / 1 rad/s", scaled),
            ObservationTerm("wheel_rate_1", terms.wheel_rate_1, {}, "phi1' / (v_ref / r)",
                            wheel_rate),
            ObservationTerm("wheel_rate_2", terms.wheel_rate_2, {}, "phi2' / (v_ref / r)",
                            wheel_rate),
            ObservationTerm("current_1", terms.current_1, {"scale": CURRENT_SCALE},
                            "i1 / 100 A", scaled),
            ObservationTerm("current_2", terms.current_2, {"scale": CURRENT_SCALE},
                            "i2 / 100 A", scaled),
            ObservationTerm("previous_action_1", terms.previous_action_1, {}, "a1 (last step)",
                            unscaled),
            ObservationTerm("previous_action_2", terms.previous_action_2, {}, "a2 (last step)",
                            unscaled),
            ObservationTerm("cross_track_integral", terms.cross_track_integral,
                            {"scale": INTEGRAL_SCALE}, "int e dt / 1 m s, within +-2 m s",
                            scaled),
        )

    def reward_terms(self) -> tuple[RewardTerm, ...]:
        """The reward's factors and summands (see :mod:`diffdrive_gym.engine.terms`)."""
        parts = [
            RewardTerm("speed", terms.speed_gate, 1.0, "gate", {"width": SPEED_WIDTH}),
            RewardTerm("track", terms.track_reward, self.track_weight, "sum",
                       {"length": self.track_length}),
            RewardTerm("heading", terms.heading_reward, self.heading_weight, "sum"),
        ]
        if self.approach_weight > 0:
            parts.append(RewardTerm("approach", terms.track_reward, self.approach_weight,
                                    "sum", {"length": self.approach_length}))
        parts.append(RewardTerm("effort", terms.effort_penalty, self.effort_weight, "penalty"))
        if self.action_rate_weight > 0:
            parts.append(RewardTerm("action_rate", terms.action_rate_penalty,
                                    self.action_rate_weight, "penalty",
                                    {"scale": self.action_rate_scale}))
        return (*parts, *self.extra_rewards)

    def termination_terms(self) -> tuple[TerminationTerm, ...]:
        """Reasons to end an episode early, in order of precedence."""
        return (
            TerminationTerm("cross_track_error", terms.off_track,
                            {"limit": self.max_cross_track}),
            TerminationTerm("heading_error", terms.heading_off,
                            {"limit": self.max_heading_error}),
            *self.extra_terminations,
        )

    def observation_names(self) -> tuple[str, ...]:
        """The name of each observation component, in order (the observation terms)."""
        return tuple(term.name for term in self.observation_terms())

    def termination_reasons(self) -> tuple[str, ...]:
        """Names of ``info["termination_reason"]`` codes: 0 none, then the terms, then
        a non-finite state."""
        return (NONE, *(term.name for term in self.termination_terms()), NON_FINITE_NAME)

    def settings_array(self) -> np.ndarray:
        """The ``settings`` row of the compiled step, (N_SETTINGS,) float64."""
        noise = self.observation_noise
        values = {"control_dt": self.control_dt, "v_max": self.v_max, "v_ref": self.v_ref,
                  "observation_bound": OBSERVATION_BOUND, "integral_limit": INTEGRAL_LIMIT,
                  "noise_on": float(any(v > 0 for v in noise.values())),
                  "encoder_ticks": float(self.encoder_resolution),
                  **{f"noise_{name}": noise.get(name, 0.0) for name in NOISE_QUANTITIES}}
        row = np.array([values[name] for name in SETTING_NAMES])
        assert row.shape == (N_SETTINGS,)
        return row

    # Episodes ----------------------------------------------------------------------------

    def check_options(self, options: Mapping[str, Any] | None) -> dict[str, Any]:
        """Validated reset options (ValueError naming the option and its rule)."""
        if options is None:
            return {}
        if not isinstance(options, Mapping):
            raise ValueError(f"options must be a dict, got {type(options).__name__}")
        unknown = sorted(map(str, set(options) - set(self.RESET_OPTIONS)))
        if unknown:
            raise ValueError(
                f"unknown reset option(s) {unknown}; allowed: {list(self.RESET_OPTIONS)}")
        checked: dict[str, Any] = {}
        if "motor_constants" in options:
            k = finite_vector("options['motor_constants']", options["motor_constants"], 2)
            lo, hi = self.motor_constant_bounds
            if np.any((k < lo) | (k > hi)):
                raise ValueError(
                    f"options['motor_constants'] {options['motor_constants']!r} (N m/A) lies "
                    f"outside the range the env was made for, motor_constant_bounds "
                    f"{(lo, hi)} (it fixes the RK4 substeps); to widen it, make the env with "
                    f"motor_constant_bounds=({min(lo, *k)}, {max(hi, *k)})"
                )
            checked["motor_constants"] = k
        if "initial_pose" in options:
            checked["initial_pose"] = finite_vector("options['initial_pose']",
                                                    options["initial_pose"], 3)
        return checked

    def new_geometry(self, rng: np.random.Generator, options: Mapping[str, Any]) -> np.ndarray:
        """This episode's reference geometry row (may draw from ``rng``)."""
        raise NotImplementedError

    def start_pose(self, geometry: np.ndarray, offset: float, heading: float) -> np.ndarray:
        """(x, y, theta) ``offset`` m left of the reference's start, ``heading`` rad off."""
        raise NotImplementedError

    def drawing(self, geometry: np.ndarray) -> dict[str, Any]:
        """The renderer's keywords that draw the reference."""
        raise NotImplementedError
