"""What a task is to the engine: its settings and everything task-specific it declares.

A task is a frozen dataclass of settings (:mod:`diffdrive_gym.engine.settings`) made with
the :func:`task_dataclass` decorator, on :class:`Task`, which holds the settings every
task has (the robot's actuation, its motors, the realism options, extra terms). A task
class declares, as class attributes and methods:

- ``geometry``: its reference or goal (:class:`~diffdrive_gym.engine.geometry.Geometry`):
  the row per robot and the ``measure`` kernel that fills the quantities;
- ``QUANTITIES``: its named quantities (:class:`Quantity`: errors, distances, speeds),
  which are measured by a sensor (``observation_noise`` is defined on these and on the
  robot's own sensors, ``slots.ROBOT_SENSORS``), and which ``info`` reports;
- ``DERIVE``: a kernel ``derive(s, p, quantities)`` writing the quantities computed from
  the robot's state alone (e.g. its speed from the wheel rates), run on the true state
  and again on the measured one;
- ``MEMORY`` and ``REMEMBER``: the memory it keeps (:class:`MemorySlot`) and the kernel
  ``remember(s, p, settings, quantities, memory)`` that updates it from what the sensors
  measured after each step (e.g. a cross-track integral);
- ``ROW_SETTINGS``: the settings its kernels read each step (``SET_<NAME>``, values from
  :meth:`Task.row_settings`);
- ``OBSERVATION_TERMS``, ``REWARD_TERMS``, ``TERMINATION_TERMS``: its terms
  (:mod:`diffdrive_gym.engine.terms`), whose declared settings become its fields;
- ``OBSERVATION_GROUPS``: None for a flat Box observation, or the Dict keys and sizes
  (a goal task: ``observation``, ``achieved_goal``, ``desired_goal``);
- its start distribution (:meth:`Task.start_episode`), reset options
  (``RESET_OPTIONS``, :meth:`Task.check_options`), drawing (:meth:`Task.shapes`,
  :meth:`Task.readout`), the agents' decoding (:meth:`Task.decode`) and its default
  episode length (``MAX_EPISODE_STEPS``).

The engine (:mod:`~diffdrive_gym.engine.assemble`, :mod:`~diffdrive_gym.engine.step`,
:mod:`~diffdrive_gym.engine.batch`) reads only these.
"""

from __future__ import annotations

import dataclasses
import itertools
from collections.abc import Callable, Mapping
from typing import Any, ClassVar

import numpy as np

from diffdrive_gym.engine import slots
from diffdrive_gym.engine.geometry import Geometry
from diffdrive_gym.engine.settings import (
    Integer,
    IntegerOrRange,
    Items,
    Number,
    Range,
    SettingSpec,
    StandardDeviations,
    setting,
    spec_of,
)
from diffdrive_gym.engine.shapes import Reading
from diffdrive_gym.engine.terms import (
    OBSERVATION_BOUND,
    ObservationTerm,
    RewardTerm,
    TerminationTerm,
)
from diffdrive_gym.simulation.layout import PARAMETER_NAMES
from diffdrive_gym.simulation.params import RobotParams
from diffdrive_gym.validation import FrozenMapping, finite_vector

NONE, NON_FINITE_NAME = "none", "non_finite_state"

LOW_COST_ROBOT: dict[str, Any] = {
    "observation_noise": {
        "wheel_rates": 0.13,         # rad/s: 1 % of the 13.3 rad/s cruise rate (2 m/s / r),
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
"""What a low-cost robot's own sensors, bus and build give, for any task (its
``*Randomized`` ids add the noise of the task's own measured quantities)."""
MAX_ACTION_DELAY = 100
"""Control steps: the longest action delay a task may be given (5 s at 0.05 s)."""


@dataclasses.dataclass(frozen=True)
class Quantity:
    """One of a task's named quantities (a slot of its ``quantities`` row).

    Attributes:
        name: an identifier; the kernels' constant is ``QTY_<NAME>``.
        unit: its unit ("m", "rad", "m/s", "-").
        doc: one line, what it is.
        measured: a sensor measures it: ``observation_noise[name]`` (a standard
            deviation in ``unit``) adds Gaussian noise to what the observation sees.
        info: ``info[name]`` reports its true value.
    """

    name: str
    unit: str
    doc: str
    measured: bool = False
    info: bool = True


@dataclasses.dataclass(frozen=True)
class MemorySlot:
    """One number a task keeps per robot between steps (``MEM_<NAME>``)."""

    name: str
    unit: str
    doc: str


class UnknownSettingError(TypeError, ValueError):
    """An argument that names no setting: a ValueError like every bad input here, and the
    TypeError Python raises for an unexpected keyword argument (clients such as TorchRL
    probe optional keyword arguments and catch that)."""


class PerTask:
    """A check that depends on the task class (e.g. which quantities take noise)."""

    def __init__(self, make: Callable[[type], Callable[[str, Any], Any]]) -> None:
        self.make = make

    def for_task(self, task_class: type) -> Callable[[str, Any], Any]:
        return self.make(task_class)

    def __call__(self, name: str, value: Any) -> Any:  # pragma: no cover - resolved first
        raise TypeError("a PerTask check is resolved with for_task(task_class) first")


class OptionalCheck:
    """None, or a value ``check`` accepts."""

    def __init__(self, check: Callable[[str, Any], Any], none_means: str) -> None:
        self.check, self.none_means = check, none_means

    @property
    def allowed(self) -> str:
        return f"None ({self.none_means}) or {getattr(self.check, 'allowed', '')}"

    def __call__(self, name: str, value: Any) -> Any:
        return None if value is None else self.check(name, value)


VARIABLE_PARAMETERS = tuple(name for name in PARAMETER_NAMES if name not in ("K1", "K2"))


class ParamRanges:
    """``{field: (lo, hi)}`` for RobotParams fields other than K1, K2, each corner a valid
    robot."""

    allowed = "{RobotParams field other than K1, K2: (lo, hi)}"

    def __call__(self, name: str, value: Any) -> FrozenMapping:
        if not isinstance(value, Mapping):
            raise ValueError(f"{name} must be a dict {{field: (lo, hi)}}, got {value!r}")
        unknown = sorted(map(str, set(value) - set(VARIABLE_PARAMETERS)))
        if unknown:
            raise ValueError(f"{name} has unknown field(s) {unknown} (K1, K2 follow "
                             f"motor_constant_range); fields: {list(VARIABLE_PARAMETERS)}")
        checked = {}
        for field in (n for n in PARAMETER_NAMES if n in value):
            lo, hi = Range(Number())(f"{name}[{field!r}]", value[field])
            for bound in (lo, hi):
                try:
                    RobotParams(**{field: bound})
                except ValueError as error:
                    raise ValueError(f"{name}[{field!r}] = {value[field]!r} admits an "
                                     f"invalid robot: {error}") from None
            checked[field] = (lo, hi)
        return FrozenMapping(checked)


def _noise_check(task_class: type) -> StandardDeviations:
    return StandardDeviations(task_class.noise_units())


def setting_fields(task_class: type) -> tuple[tuple[dataclasses.Field, SettingSpec], ...]:
    """(field, spec) of every setting of a task class, in field order."""
    return tuple((field, spec_of(field)) for field in dataclasses.fields(task_class)
                 if spec_of(field) is not None)


def resolved_check(task_class: type, spec: SettingSpec) -> Callable[[str, Any], Any]:
    """The spec's check for this task class."""
    check = spec.check
    return check.for_task(task_class) if isinstance(check, PerTask) else check


def task_dataclass(cls: type) -> type:
    """Make ``cls`` (a subclass of :class:`Task`) a frozen dataclass whose fields are its
    own settings plus those its terms declare (``Setting`` weights and parameters), and
    derive ``EPISODE_SETTINGS`` from them. Apply it to every task class."""
    inherited = {f.name for c in cls.__mro__[1:] if dataclasses.is_dataclass(c)
                 for f in dataclasses.fields(c)}
    own = dict(cls.__dict__.get("__annotations__", {}))
    added = {}
    for term in (*cls.OBSERVATION_TERMS, *cls.REWARD_TERMS, *cls.TERMINATION_TERMS):
        for name, declared in term.settings():
            if name in inherited or name in own or name in added:
                continue
            added[name] = declared
    for name, declared in added.items():
        setattr(cls, name, dataclasses.field(default=declared.default,
                                             metadata={"setting": declared.spec()}))
    cls.__annotations__ = {**own, **{name: "float" for name in added}}
    cls = dataclasses.dataclass(frozen=True)(cls)
    cls.EPISODE_SETTINGS = tuple(field.name for field, spec in setting_fields(cls)
                                 if spec.episode)
    fields = {field.name for field in dataclasses.fields(cls)}
    for term in (*cls.OBSERVATION_TERMS, *cls.REWARD_TERMS, *cls.TERMINATION_TERMS):
        missing = sorted({field for _, _, field in term.fields_read()} - fields)
        if missing:
            raise TypeError(f"{cls.__name__}: term {term.name!r} reads unknown settings "
                            f"{missing}")
    return cls


@task_dataclass
class Task:
    """What every task has: the robot's actuation, motors, realism options and extra
    terms. Lengths m, angles rad, speeds m/s, voltages V. Subclasses (with
    :func:`task_dataclass`) declare the rest (see the module docstring)."""

    control_dt: float = setting(0.05, "control period (the RK4 substeps run inside it)",
                                Number(0.0, 1.0, lo_open=True), unit="s")
    v_max: float = setting(24.0, "voltage at action +-1",
                           Number(0.0, 1000.0, lo_open=True), unit="V")
    motor_constant_range: tuple[float, float] = setting(
        (0.95, 1.05), "K1 and K2 drawn independently uniform per episode", Range(),
        unit="N m/A", episode=True)
    motor_constant_bounds: tuple[float, float] | None = setting(
        None, "every K1, K2 the env may be given (reset option ``motor_constants``, a "
        "later ``motor_constant_range``): the RK4 substeps are fixed from it",
        OptionalCheck(Range(), "the range widened to at least (0.9, 1.1)"), unit="N m/A")
    observation_noise: Mapping[str, float] = setting(
        {}, "standard deviations of Gaussian sensor noise per measured quantity, drawn "
        "per step from a generator per robot seeded at reset; rewards and terminations "
        "see the truth", PerTask(_noise_check), episode=True)
    action_delay: int | tuple[int, int] = setting(
        0, "control steps between a command and its application, or (lo, hi) drawn per "
        "episode; the first k steps apply zero volts",
        IntegerOrRange(0, MAX_ACTION_DELAY), unit="steps")
    encoder_resolution: int = setting(
        0, "ticks per wheel revolution (0: ideal rates); the wheel rates are then the "
        "change of the counts over a control step", Integer(0, 10**9), episode=True)
    param_ranges: Mapping[str, tuple[float, float]] = setting(
        {}, "RobotParams fields (not K1, K2) drawn uniformly per episode; the RK4 "
        "substeps are fixed from the worst corner", ParamRanges())
    extra_observations: tuple[ObservationTerm, ...] = setting(
        (), "more observation terms, appended to the task's own", Items(ObservationTerm))
    extra_rewards: tuple[RewardTerm, ...] = setting(
        (), "more reward terms, appended to the task's own", Items(RewardTerm))
    extra_terminations: tuple[TerminationTerm, ...] = setting(
        (), "more termination terms, appended to the task's own", Items(TerminationTerm))

    # Declarations (class attributes; see the module docstring) ----------------------------
    QUANTITIES: ClassVar[tuple[Quantity, ...]] = ()
    MEMORY: ClassVar[tuple[MemorySlot, ...]] = ()
    ROW_SETTINGS: ClassVar[tuple[str, ...]] = ()
    DERIVE: ClassVar[Callable | None] = None
    REMEMBER: ClassVar[Callable | None] = None
    HELPERS: ClassVar[tuple[Callable, ...]] = ()
    """Other ``@kernel`` functions the task's terms call."""
    OBSERVATION_TERMS: ClassVar[tuple[ObservationTerm, ...]] = ()
    REWARD_TERMS: ClassVar[tuple[RewardTerm, ...]] = ()
    TERMINATION_TERMS: ClassVar[tuple[TerminationTerm, ...]] = ()
    OBSERVATION_GROUPS: ClassVar[tuple[tuple[str, int], ...] | None] = None
    RESET_OPTIONS: ClassVar[tuple[str, ...]] = ("motor_constants", "initial_pose")
    MAX_EPISODE_STEPS: ClassVar[int] = 400
    REWARD_FROM_QUANTITIES: ClassVar[bool] = False
    """True if the task's reward and termination terms read only its quantities, so they
    can be recomputed from rows of them (a goal task's ``compute_reward``)."""
    MEASUREMENT: ClassVar[type | None] = None
    """What :meth:`decoder` gives: agents check that they can read it."""
    EPISODE_SETTINGS: ClassVar[tuple[str, ...]] = ()
    """Settings that may change between episodes (``set_attr``), derived from the
    settings' specs; the others are fixed when the env is made (they decide the compiled
    step, a space or the substep count)."""

    def __post_init__(self) -> None:
        for field, spec in setting_fields(type(self)):
            check = resolved_check(type(self), spec)
            self._set(field.name, check(field.name, getattr(self, field.name)))
        lo, hi = self.motor_constant_range
        if self.motor_constant_bounds is None:
            self._set("motor_constant_bounds", (min(lo, 0.9), max(hi, 1.1)))
        bounds = self.motor_constant_bounds
        if lo < bounds[0] or hi > bounds[1]:
            raise ValueError(
                f"motor_constant_range {(lo, hi)} must lie within motor_constant_bounds "
                f"{bounds}, which fix the RK4 substeps when the env is made; make the env "
                f"with motor_constant_bounds=({min(lo, bounds[0])}, {max(hi, bounds[1])})")
        self.check_consistency()
        self._check_reward_weights()

    def check_consistency(self) -> None:
        """Rules between settings (ValueError naming them); subclasses extend it."""

    def _check_reward_weights(self) -> None:
        sums = [term for term in self._declared_rewards() if term.kind == "sum"]
        total = sum(term.weight for term in sums)
        if total > 1.0:
            names = [self._weight_field(term) for term in sums]
            values = [term.weight for term in sums]
            raise ValueError(
                f"{' + '.join(names)} must be <= 1 (the reward stays in [0, 1]), got "
                f"{' + '.join(f'{v:g}' for v in values)}")

    def _weight_field(self, term: RewardTerm) -> str:
        """The setting that holds a reward term's weight (or ``<term>.weight``)."""
        declarations = {t.name: t for t in self.REWARD_TERMS}
        declared = next((field for attribute, _, field in declarations.get(
            term.name, term).fields_read() if attribute == "weight"), None)
        return declared or f"{term.name}.weight"

    def _set(self, name: str, value: Any) -> None:
        object.__setattr__(self, name, value)

    @classmethod
    def noise_units(cls) -> dict[str, str]:
        """What ``observation_noise`` takes: the measured quantities and the robot's
        sensors, name -> unit of the standard deviation."""
        own = {q.name: q.unit for q in cls.QUANTITIES if q.measured}
        return {**own, **slots.ROBOT_SENSORS}

    @property
    def max_action_delay(self) -> int:
        """The longest action delay (control steps) the task may draw."""
        delay = self.action_delay
        return delay[1] if isinstance(delay, tuple) else delay

    @classmethod
    def check_names(cls, settings: Mapping[str, Any]) -> None:
        """UnknownSettingError (a TypeError and a ValueError) for a name that is no field."""
        fields = [f.name for f in dataclasses.fields(cls)]
        unknown = sorted(set(settings) - set(fields))
        if unknown:
            raise UnknownSettingError(
                f"got an unexpected keyword argument {unknown[0]!r}: not a setting of "
                f"{cls.__name__} (unknown: {unknown}); settings: {fields}")

    def replace(self, **changes: Any) -> Task:
        """A copy with some settings changed (validated again); unknown names raise."""
        self.check_names(changes)
        return dataclasses.replace(self, **changes)

    def values(self) -> dict[str, Any]:
        """Every setting by field name."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}

    # The parts ---------------------------------------------------------------------------

    @property
    def geometry(self) -> Geometry:
        """The reference or goal (its row length may depend on the settings)."""
        raise NotImplementedError

    def observation_terms(self) -> tuple[ObservationTerm, ...]:
        """The observation, one term per component, in order: the task's own terms, then
        ``extra_observations`` (with observation groups: then the other groups' terms)."""
        own, grouped = self._split_group_terms()
        values = self.values()
        return (*(t.bind(values) for t in own), *self.extra_observations,
                *(t.bind(values) for t in grouped))

    def _split_group_terms(self) -> tuple[tuple[ObservationTerm, ...], tuple[ObservationTerm, ...]]:
        if self.OBSERVATION_GROUPS is None:
            return self.OBSERVATION_TERMS, ()
        n_grouped = sum(size for _, size in self.OBSERVATION_GROUPS[1:])
        cut = len(self.OBSERVATION_TERMS) - n_grouped
        return self.OBSERVATION_TERMS[:cut], self.OBSERVATION_TERMS[cut:]

    def observation_groups(self) -> dict[str, slice] | None:
        """None (a flat observation), or each Dict key's slice of the observation row: the
        first group holds the task's own and the extra observation terms."""
        if self.OBSERVATION_GROUPS is None:
            return None
        own, _ = self._split_group_terms()
        sizes = [len(own) + len(self.extra_observations),
                 *(size for _, size in self.OBSERVATION_GROUPS[1:])]
        edges = [0, *itertools.accumulate(sizes)]
        return {key: slice(a, b) for (key, _), a, b in
                zip(self.OBSERVATION_GROUPS, edges[:-1], edges[1:], strict=True)}

    def _declared_rewards(self) -> tuple[RewardTerm, ...]:
        values = self.values()
        return (*(t.bind(values) for t in self.REWARD_TERMS), *self.extra_rewards)

    def reward_terms(self) -> tuple[RewardTerm, ...]:
        """The reward's terms (see :mod:`diffdrive_gym.engine.terms`): the task's own, less
        optional ones whose weight is 0, then ``extra_rewards``."""
        return tuple(t for t in self._declared_rewards() if not (t.optional and t.weight == 0))

    def all_reward_terms(self) -> tuple[RewardTerm, ...]:
        """Every declared reward term, optional ones of weight 0 included."""
        return self._declared_rewards()

    def termination_terms(self) -> tuple[TerminationTerm, ...]:
        """Reasons to end an episode, in order of precedence."""
        values = self.values()
        return (*(t.bind(values) for t in self.TERMINATION_TERMS), *self.extra_terminations)

    def observation_names(self) -> tuple[str, ...]:
        return tuple(term.name for term in self.observation_terms())

    def termination_reasons(self) -> tuple[str, ...]:
        """Names of ``info["termination_reason"]`` codes: 0 none, then the terms, then
        a non-finite state."""
        return (NONE, *(term.name for term in self.termination_terms()), NON_FINITE_NAME)

    # Rows --------------------------------------------------------------------------------

    def row_settings(self) -> dict[str, float]:
        """The values of ``ROW_SETTINGS`` (subclasses that declare any provide them)."""
        return {}

    def setting_names(self) -> tuple[str, ...]:
        """The settings row: the engine's, the task's row settings, then one noise
        standard deviation per measured quantity."""
        measured = tuple(f"noise_{q.name}" for q in self.QUANTITIES if q.measured)
        return (*slots.ENGINE_SETTING_NAMES, *self.ROW_SETTINGS, *measured)

    def settings_array(self) -> np.ndarray:
        """The ``settings`` row of the compiled step, float64."""
        noise = self.observation_noise
        values = {"control_dt": self.control_dt, "v_max": self.v_max,
                  "observation_bound": OBSERVATION_BOUND,
                  "noise_on": float(any(v > 0 for v in noise.values())),
                  "encoder_ticks": float(self.encoder_resolution),
                  **{f"noise_{name}": noise.get(name, 0.0) for name in self.noise_units()},
                  **self.row_settings()}
        return np.array([values[name] for name in self.setting_names()])

    @classmethod
    def memory_names(cls) -> tuple[str, ...]:
        return (*slots.ENGINE_MEMORY_NAMES, *(m.name for m in cls.MEMORY))

    @classmethod
    def slot_constants(cls) -> dict[str, int]:
        """The task's named slots for its kernels: ``SET_*`` of its row settings and its
        quantities' noise, ``MEM_*``, ``QTY_*``, and ``N_MEMORY``, ``N_QUANTITIES``."""
        measured = [f"noise_{q.name}" for q in cls.QUANTITIES if q.measured]
        return {
            **slots.slot_constants("SET", (*cls.ROW_SETTINGS, *measured),
                                   slots.N_ENGINE_SETTINGS),
            **slots.slot_constants("MEM", [m.name for m in cls.MEMORY], slots.N_ENGINE_MEMORY),
            **slots.slot_constants("QTY", [q.name for q in cls.QUANTITIES]),
            "N_MEMORY": slots.N_ENGINE_MEMORY + len(cls.MEMORY),
            "N_QUANTITIES": len(cls.QUANTITIES),
        }

    # Episodes ----------------------------------------------------------------------------

    def check_options(self, options: Mapping[str, Any] | None) -> dict[str, Any]:
        """Validated reset options (ValueError naming the option and its rule); tasks
        with more options check theirs in :meth:`check_own_options`."""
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
        checked.update(self.check_own_options(options))
        return checked

    def check_own_options(self, options: Mapping[str, Any]) -> dict[str, Any]:
        """The task's own reset options, validated."""
        return {}

    def start_episode(self, rng: np.random.Generator, options: Mapping[str, Any],
                      geometry: np.ndarray, memory: np.ndarray) -> np.ndarray:
        """Draw this episode's start: fill ``geometry`` (the row) and the task's slots of
        ``memory`` (zeroed before), and return the start pose (x, y, theta) (the reset
        option ``initial_pose``, if given, replaces it afterwards)."""
        raise NotImplementedError

    def shapes(self, geometry: np.ndarray) -> tuple:
        """What to draw for the reference or goal (``diffdrive_gym.engine.shapes``)."""
        return ()

    def readout(self, quantities: np.ndarray) -> list[Reading]:
        """The frame's readout rows (label, value, format spec, unit) from the true
        quantities row."""
        return []

    def decoder(self, params: RobotParams) -> Callable[[np.ndarray], Any]:
        """``decode(obs) -> measurement``: the single env's observation in SI units, for
        the agents (an instance of ``MEASUREMENT``), for the nominal robot ``params``."""
        raise NotImplementedError

    def decode(self, obs: np.ndarray, params: RobotParams) -> Any:
        """The observation in SI units (see :meth:`decoder`; build that once per agent)."""
        return self.decoder(params)(obs)



@dataclasses.dataclass(frozen=True)
class EnvId:
    """One registered env id of a task (a task's ``ids.py`` lists its own).

    Attributes:
        id: the Gymnasium id, e.g. ``"DiffDriveLine-v1"``.
        env: ``"<module>:<class stem>"``: the single env is ``<stem>Env``, the vector env
            ``<stem>VectorEnv`` (e.g. ``"diffdrive_gym.tasks.line.env:DiffDriveLine"``).
        kwargs: the constructor kwargs that make this version.
        max_episode_steps: the time limit (truncation), control steps.
        summary: one line for the id tables (what the version is).
    """

    id: str
    env: str
    kwargs: Mapping[str, Any] = dataclasses.field(default_factory=dict)
    max_episode_steps: int = 400
    summary: str = ""

    @property
    def entry_point(self) -> str:
        return f"{self.env}Env"

    @property
    def vector_entry_point(self) -> str:
        return f"{self.env}VectorEnv"
