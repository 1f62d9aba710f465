"""What every agent shares: the env it runs in, decoding observations, encoding actions.

An agent is built from the env it will run in (``make_agent(name, env=env)``: a single
env, a vector env, an SB3 adapter or any wrapper around one): it reads the task (its
speed, limits and observation layout), ``v_max``, ``control_dt``, the *nominal* robot
(``params``, K1 = K2 = 1 by default) and the hub-force law from it, never the episode's
true motor constants. Without an env it assumes the default ``DiffDriveLine-v0``. It
sees only the single env's observation (float32, ``env.observation_names`` order) and
returns the action (2 float32 in [-1, 1], the voltages as fractions of ``v_max``).
"""

from __future__ import annotations

import abc
import dataclasses
import functools
import math
from typing import Any

import numpy as np

from diffdrive_gym.engine.task import Task
from diffdrive_gym.engine.terms import ObservationTerm, check_observation
from diffdrive_gym.simulation.layout import check_hub_force
from diffdrive_gym.simulation.params import RobotParams
from diffdrive_gym.tasks.line.task import LineTask
from diffdrive_gym.tasks.tracking.decoding import TrackingMeasurement
from diffdrive_gym.validation import positive_number

__all__ = ["Agent", "EnvSettings", "Integrator", "Measurement", "check_observation",
           "curvature_ahead", "curvature_preview", "decode", "unwrap_env"]


def unwrap_env(env: Any) -> Any:
    """The diffdrive-gym env inside ``env`` (Gymnasium wrappers, vector envs, the SB3
    adapter, SB3's DummyVecEnv and its wrappers), or ValueError if there is none (an
    env in another process, such as SB3's SubprocVecEnv, has none here)."""
    from diffdrive_gym.envs.base import TaskEnvMixin

    candidate = env
    for _ in range(32):  # SB3 wrappers (VecNormalize, VecMonitor, ...) chain through .venv
        if isinstance(candidate, TaskEnvMixin):
            return candidate
        unwrapped = getattr(candidate, "unwrapped", None)
        if isinstance(unwrapped, TaskEnvMixin):
            return unwrapped
        envs = getattr(candidate, "envs", None)  # SB3's DummyVecEnv: its (alike) envs
        candidate = envs[0] if isinstance(envs, list) and envs else getattr(
            candidate, "venv", None)
        if candidate is None:
            break
    raise ValueError(f"env must be a diffdrive-gym env (or a wrapper of one), got {env!r}")


@dataclasses.dataclass(frozen=True)
class EnvSettings:
    """The env an agent runs in.

    Attributes:
        task: the task (speeds, limits, observation terms); default ``LineTask()``.
        params: the nominal robot (K1 = K2 = 1 unless told otherwise).
        hub_force: "wheel" or "post".
    """

    task: Task = dataclasses.field(default_factory=LineTask)
    params: RobotParams = dataclasses.field(default_factory=RobotParams)
    hub_force: str = "wheel"

    def __post_init__(self) -> None:
        if not isinstance(self.task, Task):
            raise ValueError(f"task must be a Task, got {self.task!r}")
        object.__setattr__(self, "params", RobotParams.coerce(self.params))
        object.__setattr__(self, "hub_force", check_hub_force(self.hub_force))

    @classmethod
    def from_env(cls, env: Any) -> EnvSettings:
        """The settings of a diffdrive-gym env (or any wrapper around one)."""
        inner = unwrap_env(env)
        return cls(inner.task, inner.params, inner.hub_force)

    @property
    def v_ref(self) -> float:
        """m/s, the task's target forward speed (tracking tasks)."""
        v_ref = getattr(self.task, "v_ref", None)
        if v_ref is None:
            raise ValueError(f"{type(self.task).__name__} has no target speed v_ref: this "
                             "agent follows a reference (a tracking task: line or path)")
        return v_ref

    @property
    def v_max(self) -> float:
        """V, the voltage at action +-1."""
        return self.task.v_max

    @property
    def control_dt(self) -> float:
        """s, the control period."""
        return self.task.control_dt

    @functools.cached_property
    def observation_terms(self) -> tuple[ObservationTerm, ...]:
        """The task's observation terms (built once: ``act`` decodes with them each step)."""
        return self.task.observation_terms()

    @functools.cached_property
    def decoder(self) -> Any:
        """The task's decoding (built once: ``act`` decodes with it each step)."""
        return self.task.decoder(self.params)

    @functools.cached_property
    def observation_index(self) -> dict[str, int]:
        """Observation name -> its index."""
        return {term.name: k for k, term in enumerate(self.observation_terms)}

    @property
    def observation_names(self) -> tuple[str, ...]:
        """The env's observation components, in order."""
        return tuple(self.observation_index)

    @property
    def wheel_rate(self) -> float:
        """rad/s, the wheel rate that drives at v_ref (v = r phi')."""
        return self.v_ref / self.params.r


Measurement = TrackingMeasurement
"""A tracking task's observation decoded into SI units (its task's ``decoder``)."""


def curvature_preview(m: TrackingMeasurement) -> tuple[np.ndarray, np.ndarray] | None:
    """(distances m, curvatures 1/m) of the path ahead, from the decoded observation, or
    None if the task observes no curvature (the line task)."""
    return m.curvature_preview


def curvature_ahead(m: TrackingMeasurement, distance: float) -> float | None:
    """1/m, the path's curvature ``distance`` m ahead of the foot point, interpolated
    linearly in the preview (held beyond its last point); None on the line task."""
    preview = curvature_preview(m)
    if preview is None:
        return None
    return float(np.interp(distance, *preview))


def decode(obs: Any, settings: EnvSettings) -> Any:
    """The observation in SI units, as the env's task decodes it (``task.decoder``: a
    :class:`~diffdrive_gym.tasks.tracking.decoding.TrackingMeasurement` for the line and
    path tasks)."""
    return settings.decoder(obs)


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
        """Zero the integral; the next :meth:`update` only starts integrating."""
        self.value = 0.0
        self._started = False

    def update(self, x: float) -> float:
        """Add x * dt (if |x| <= band and this is not the first call); the integral."""
        if self._started and abs(x) <= self.band:
            self.value = min(max(self.value + x * self.dt, -self.limit), self.limit)
        self._started = True
        return self.value


class Agent(abc.ABC):
    """A controller for a diffdrive-gym task: ``reset()`` per episode, ``act(obs)`` per step.

    Args:
        env: the env the agent will run in (single, vector, SB3 adapter, or a wrapper):
            its task, nominal robot and hub-force law. Default: ``DiffDriveLine-v0``.
        v_ref, v_max, control_dt, params, hub_force: without an env, the settings of the
            default line env to change (m/s, V, s, RobotParams or dict, "wheel"/"post");
            with an env they must not be given (the env's are used).
    """

    name: str = "agent"
    reads: type | None = TrackingMeasurement
    """What the agent reads from its task's decoding (``task.MEASUREMENT``): a task whose
    decoding gives something else makes ``__init__`` raise ValueError. None: any task."""

    def __init__(
        self,
        env: Any = None,
        *,
        v_ref: float | None = None,
        v_max: float | None = None,
        control_dt: float | None = None,
        params: RobotParams | dict | None = None,
        hub_force: str | None = None,
    ) -> None:
        overrides = {k: v for k, v in (("v_ref", v_ref), ("v_max", v_max),
                                       ("control_dt", control_dt)) if v is not None}
        if env is not None:
            given = sorted([*overrides, *(["params"] if params is not None else []),
                            *(["hub_force"] if hub_force is not None else [])])
            if given:
                raise ValueError(f"{given} come from the env; pass either env or settings")
            self.settings = EnvSettings.from_env(env)
        else:
            self.settings = EnvSettings(LineTask().replace(**overrides),
                                        RobotParams.coerce(params), hub_force or "wheel")
        measurement = type(self.settings.task).MEASUREMENT
        if self.reads is not None and not (measurement and issubclass(measurement, self.reads)):
            raise ValueError(
                f"agent {self.name!r} reads a {self.reads.__name__} and cannot run "
                f"{type(self.settings.task).__name__}, whose observation decodes to "
                f"{measurement.__name__ if measurement else 'nothing'}; use an agent made for "
                "that task")

    @property
    def n_observations(self) -> int:
        """The length of the observation the agent takes (the env's observation names)."""
        return len(self.settings.observation_names)

    @abc.abstractmethod
    def reset(self) -> None:
        """Forget the previous episode (integrators, memory). Call after ``env.reset``."""

    @abc.abstractmethod
    def act(self, obs: np.ndarray) -> np.ndarray:
        """The action for the single env's observation ``obs``: float32 (2,) in [-1, 1]."""

    def turn_wheel_rates(self, speed: float, curvature: float) -> np.ndarray:
        """rad/s (2,), the wheel-rate offsets (phi1', phi2') - speed / r that drive an arc
        of ``curvature`` (1/m, left > 0) at ``speed`` (m/s).

        Yaw rate = speed * curvature = r (phi1' - phi2') / (2 w) (wheel 1 at -w R.y, on
        the right, faster for a left turn), so phi1' - phi2' = 2 w speed curvature / r,
        split evenly: +-w speed curvature / r.
        """
        p = self.settings.params
        half = p.w * speed * curvature / p.r
        return np.array([half, -half])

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
