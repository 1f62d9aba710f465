"""What every agent shares: the env it runs in, decoding observations, encoding actions.

An agent is built from the env it will run in (``make_agent(name, env=env)``: a single
env, a vector env, an SB3 adapter or any wrapper around one): it reads the task (its
speed, limits and observation layout), ``v_max``, ``control_dt``, the *nominal* robot
(``params``, K1 = K2 = 1 by default) and the hub-force law from it, never the episode's
true motor constants. Without an env it assumes the default ``DiffDriveLine-v0``. It
sees only the env's observation (float32, ``env.observation_names`` order): one
(n_obs,), or a batch (n, n_obs) from a vector env, one row per robot. It returns the
action, (2,) or (n, 2) float32 in [-1, 1] (the voltages as fractions of ``v_max``), and
keeps its memory (integrators, command history) per row.
"""

from __future__ import annotations

import abc
import dataclasses
import functools
import math
from collections.abc import Mapping
from typing import Any, Protocol

import numpy as np

from diffdrive_gym.engine.task import Task
from diffdrive_gym.engine.terms import ObservationTerm, check_observation
from diffdrive_gym.simulation.layout import check_hub_force
from diffdrive_gym.simulation.params import RobotParams
from diffdrive_gym.tasks.line.task import LineTask
from diffdrive_gym.tasks.tracking.decoding import TrackingMeasurement
from diffdrive_gym.validation import positive_number

__all__ = ["Agent", "EnvSettings", "Integrator", "Measurement", "RowArray", "RowMemory",
           "check_observation", "curvature_ahead", "curvature_preview", "decode", "decode_rows",
           "interp_rows", "row_indices", "unwrap_env"]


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
"""A tracking task's observation decoded into SI units (its task's ``decoder``): for one
observation, or with a leading row axis for a batch."""


def interp_rows(x: Any, xp: np.ndarray, fp: np.ndarray) -> np.ndarray:
    """``np.interp(x, xp, fp[j])`` for every row j of ``fp`` (..., k) at once, with
    np.interp's arithmetic (the same numbers): x scalar or (m,) -> (...,) or (..., m).

    xp (k,) increasing; beyond its ends fp's end values are held.
    """
    x = np.asarray(x, dtype=np.float64)
    xp = np.asarray(xp, dtype=np.float64)
    fp = np.asarray(fp, dtype=np.float64)
    j = np.clip(np.searchsorted(xp, x, side="right") - 1, 0, max(len(xp) - 2, 0))
    first = np.take(fp, np.zeros_like(j), axis=-1)
    if len(xp) == 1:
        return first
    lo, hi = np.take(fp, j, axis=-1), np.take(fp, j + 1, axis=-1)
    slope = (hi - lo) / (xp[j + 1] - xp[j])
    inside = np.where(x == xp[j], lo, slope * (x - xp[j]) + lo)
    last = np.take(fp, np.full_like(j, len(xp) - 1), axis=-1)
    return np.where(x < xp[0], first, np.where(x >= xp[-1], last, inside))


def curvature_preview(m: TrackingMeasurement) -> tuple[np.ndarray, np.ndarray] | None:
    """(distances (k,) m, curvatures 1/m: (k,), or (n, k) for a batch) of the path ahead,
    from the decoded observation, or None if the task observes no curvature (the line
    task)."""
    return m.curvature_preview


def curvature_ahead(m: Measurement, distance: float) -> float | np.ndarray | None:
    """1/m, the path's curvature ``distance`` m ahead of the foot point (a float, or (n,)
    for a batch), interpolated linearly in the preview (held beyond its last point); None
    on the line task."""
    preview = curvature_preview(m)
    if preview is None:
        return None
    curvature = interp_rows(distance, *preview)
    return float(curvature) if curvature.ndim == 0 else curvature


def decode_rows(obs: Any, settings: EnvSettings) -> Any:
    """A checked batch (the decoder's ``batch``: float64 (n, n_obs) for a tracking task)
    decoded by the env's task (``decoder.rows``): every field with a leading row axis."""
    return settings.decoder.rows(obs)


def decode(obs: Any, settings: EnvSettings) -> Any:
    """The observation in SI units, as the env's task decodes it (``task.decoder``: a
    :class:`~diffdrive_gym.tasks.tracking.decoding.TrackingMeasurement` for the line and
    path tasks), for one observation or, with a leading row axis, a batch."""
    return settings.decoder(obs)


class RowMemory(Protocol):
    """Per-row memory of an agent (:meth:`Agent.remember`), e.g. an integrator per robot.

    ``start(n)`` makes it new for n rows, ``reset(rows)`` forgets the given rows (int64
    indices), ``state()`` lists its per-row arrays (leading axis: the rows) and
    ``set_state(arrays)`` replaces them (e.g. by a subset of the rows, for
    ``Agent.act(obs, rows)``).
    """

    def start(self, n: int) -> None: ...

    def reset(self, rows: np.ndarray) -> None: ...

    def state(self) -> list[np.ndarray]: ...

    def set_state(self, arrays: list[np.ndarray]) -> None: ...


class Integrator:
    """Clamped integrals of a measured signal, int x dt, one per row, for the agents'
    integral action (a :class:`RowMemory`).

    Updated the way the env keeps its cross-track integral: after each step, i.e. not on
    a row's first ``update`` after a reset (the observation of the reset state). The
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
        self.start(1)

    def start(self, n: int) -> None:
        """n new rows: integrals 0, not started."""
        self.value = np.zeros(n)
        self._started = np.zeros(n, dtype=bool)

    def reset(self, rows: np.ndarray | None = None) -> None:
        """Forget ``rows`` (indices or a mask; all if None)."""
        rows = slice(None) if rows is None else rows
        self.value[rows] = 0.0
        self._started[rows] = False

    def state(self) -> list[np.ndarray]:
        return [self.value, self._started]

    def set_state(self, arrays: list[np.ndarray]) -> None:
        self.value, self._started = arrays

    def update(self, x: np.ndarray) -> np.ndarray:
        """Add x * dt where |x| <= band and the row has started, x (n,); the integrals (n,)."""
        added = np.minimum(np.maximum(self.value + x * self.dt, -self.limit), self.limit)
        self.value = np.where(self._started & (np.abs(x) <= self.band), added, self.value)
        self._started[:] = True
        return self.value


class RowArray:
    """A per-row array ``value`` (n, ``*shape``) of numpy ``dtype``, ``fill`` when new (a
    :class:`RowMemory`)."""

    def __init__(self, shape: tuple[int, ...] = (), fill: float = 0.0,
                 dtype: str = "float64") -> None:
        self.shape, self.fill, self.dtype = tuple(shape), fill, dtype
        self.start(1)

    def start(self, n: int) -> None:
        self.value = np.full((n, *self.shape), self.fill, dtype=self.dtype)

    def reset(self, rows: np.ndarray) -> None:
        self.value[rows] = self.fill

    def state(self) -> list[np.ndarray]:
        return [self.value]

    def set_state(self, arrays: list[np.ndarray]) -> None:
        (self.value,) = arrays


def batch_rows(batch: Any) -> int:
    """The rows of a checked batch: (n, n_obs), or a Dict of (n, k) arrays (goal envs)."""
    if isinstance(batch, Mapping):
        return len(next(iter(batch.values())))
    return len(batch)


def row_indices(rows: Any, n: int | None) -> np.ndarray:
    """``rows`` (an index, indices or a boolean mask of n) as int64 indices, or ValueError
    (n None: any number of rows)."""
    array = np.asarray(rows)
    if array.dtype == np.bool_:
        if array.ndim != 1 or (n is not None and array.shape != (n,)):
            raise ValueError(f"rows as a mask must have shape ({n},), got {array.shape}")
        return np.flatnonzero(array)
    if array.ndim > 1 or (array.size and not np.issubdtype(array.dtype, np.integer)):
        raise ValueError(f"rows must be row indices or a boolean mask, got {rows!r}")
    indices = np.atleast_1d(array).astype(np.int64)
    if np.any(indices < 0) or (n is not None and np.any(indices >= n)):
        raise ValueError(f"rows must be in 0..{'n - 1' if n is None else n - 1}, got "
                         f"{indices.tolist()}")
    return indices


class Agent(abc.ABC):
    """A controller for a diffdrive-gym task: ``reset()`` per episode, ``act(obs)`` per step.

    ``act`` takes one observation (n_obs,) and returns (2,), or a batch (n, n_obs) (a
    vector env's) and returns (n, 2), with the agent's memory kept per row: the rows
    must stay the same robots from one call to the next. ``reset()`` forgets every row
    (the next ``act`` may bring any number of rows); ``reset(rows)`` forgets only those
    (indices or a boolean mask), e.g. the envs a vector env has just restarted.

    Args:
        env: the env the agent will run in (single, vector, SB3 adapter, or a wrapper):
            its task, nominal robot and hub-force law. Default: ``DiffDriveLine-v0``.
        v_ref, v_max, control_dt, params, hub_force: without an env, the settings of the
            default line env to change (m/s, V, s, RobotParams or dict, "wheel"/"post");
            with an env they must not be given (the env's are used).

    A subclass implements :meth:`act_rows` and registers its per-row memory with
    :meth:`remember`.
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
        self._memories: list[RowMemory] = []
        self.n_rows: int | None = None
        """Rows of the batch the agent acts on (None: any, until the next ``act``)."""

    @property
    def n_observations(self) -> int:
        """The length of the observation the agent takes (the env's observation names)."""
        return len(self.settings.observation_names)

    def remember(self, memory: Any) -> Any:
        """Register per-row memory (:class:`RowMemory`, or another agent this one runs)
        for :meth:`reset` and :meth:`act` to manage; returns it."""
        self._memories.append(memory)
        return memory

    def reset(self, rows: Any = None) -> None:
        """Forget the previous episode (integrators, memory) of every row, or of ``rows``
        (indices or a boolean mask over the batch). Call after ``env.reset``."""
        if rows is None:
            self.n_rows = None
            return
        if self.n_rows is None:  # every row is new already
            row_indices(rows, None)
            return
        indices = row_indices(rows, self.n_rows)
        for memory in self._memories:
            memory.reset(indices)

    def act(self, obs: np.ndarray, rows: Any = None) -> np.ndarray:
        """The action for one observation (n_obs,): float32 (2,), or for a batch
        (n, n_obs): float32 (n, 2), in [-1, 1].

        ``rows`` (indices or a boolean mask): ``obs`` holds only these rows of the batch
        the agent acts on (one observation per row, in order); the other rows' memory is
        left as it is (e.g. an episode's last observation, or a restarted env's first).
        """
        batch, single = self.settings.decoder.batch(obs)
        n = batch_rows(batch)
        if rows is None:
            if self.n_rows is None:
                self.start(n)
            elif n != self.n_rows:
                raise ValueError(f"obs has {n} row(s), but the agent holds the memory "
                                 f"of {self.n_rows}: call reset() before acting on another "
                                 "batch")
            actions = self.act_rows(batch)
        else:
            if self.n_rows is None:
                raise ValueError("act(obs, rows) acts on rows of a batch: act on the whole "
                                 "batch first (or start(n))")
            indices = row_indices(rows, self.n_rows)
            if len(indices) != n:
                raise ValueError(f"obs has {n} row(s) for {len(indices)} rows")
            actions = self._act_on(indices, batch)
        return actions[0] if single else actions

    def _act_on(self, indices: np.ndarray, batch: np.ndarray) -> np.ndarray:
        """act_rows on the rows ``indices`` only: their memory in, the result written back."""
        full = self.state()
        n_rows = self.n_rows
        self.set_state([array[indices] for array in full])
        try:
            return self.act_rows(batch)
        finally:
            for array, part in zip(full, self.state(), strict=True):
                array[indices] = part
            self.set_state(full)
            self.n_rows = n_rows

    # An agent is itself row memory, so that one agent may run another (PPO its LQR).

    def start(self, n: int) -> None:
        """Make every row's memory new for a batch of n rows."""
        for memory in self._memories:
            memory.start(n)
        self.n_rows = n

    def state(self) -> list[np.ndarray]:
        """The row numbers, then the per-row arrays of every memory, in order."""
        rows = np.arange(self.n_rows or 0)
        return [rows, *(array for memory in self._memories for array in memory.state())]

    def set_state(self, arrays: list[np.ndarray]) -> None:
        self.n_rows = len(arrays[0])
        at = 1
        for memory in self._memories:
            count = len(memory.state())
            memory.set_state(list(arrays[at:at + count]))
            at += count

    @abc.abstractmethod
    def act_rows(self, obs: np.ndarray) -> np.ndarray:
        """The actions for a checked batch, float64 (n, n_obs): float32 (n, 2) in [-1, 1]."""

    def turn_wheel_rates(self, speed: float, curvature: Any) -> np.ndarray:
        """rad/s (2,) (or (n, 2) for curvatures (n,)), the wheel-rate offsets (phi1',
        phi2') - speed / r that drive an arc of ``curvature`` (1/m, left > 0) at ``speed``
        (m/s).

        Yaw rate = speed * curvature = r (phi1' - phi2') / (2 w) (wheel 1 at -w R.y, on
        the right, faster for a left turn), so phi1' - phi2' = 2 w speed curvature / r,
        split evenly: +-w speed curvature / r.
        """
        p = self.settings.params
        half = np.asarray(p.w * speed * curvature / p.r)
        return np.stack([half, -half], axis=-1)

    def feedforward_volts(self, wheel_rates: np.ndarray) -> np.ndarray:
        """V (..., 2), the steady-state voltages V_i = K_i phi_i' of the nominal motors.

        In steady straight driving the motors carry no current (no friction in the
        model), so the back-EMF K phi' is all the voltage.
        """
        p = self.settings.params
        return np.array([p.K1, p.K2]) * np.asarray(wheel_rates, dtype=np.float64)

    def to_action(self, volts: np.ndarray) -> np.ndarray:
        """Voltages (..., 2) V as the env's action: float32, V / v_max clipped to [-1, 1]."""
        action = np.asarray(volts, dtype=np.float64) / self.settings.v_max
        return np.minimum(np.maximum(action, -1.0), 1.0).astype(np.float32)
