"""A task's named parts: observation, reward and termination terms.

Each term is one small ``@kernel`` function with a name, a docstring that states its
unit, and its own settings (``params``, passed to the function after the fixed
arguments, in order). Every term function has the signature::

    term(s, p, settings, quantities, memory, action, *params) -> float

with s (9,) the robot's state, p (11,) its parameters (``layout`` order), ``settings``
the settings row, ``quantities`` the task's named quantities (what it measures about the
robot against its reference or goal: ``QTY_*`` of the task) and ``memory`` the memory row
(slots in :mod:`diffdrive_gym.engine.slots` and the task's ``MEM_*``), and ``action`` (2,)
the action applied in this step (clipped to [-1, 1]; zeros at reset). ``memory`` still
holds the previous step's action while rewards and terminations are computed;
observations see it updated.

:mod:`diffdrive_gym.engine.assemble` compiles the terms of a task into one batched step:

- observation k = clip(term_k(...), +-observation_bound), float32;
- reward = prod(gates) * sum(w_i sum_i) * prod(1 - w_j penalty_j)
  - sum(w_c cost_c) + sum(w_b bonus_b): every term's value lies in [0, 1], the sum
  weights add up to at most 1 and the penalty weights lie in [0, 1], so without cost and
  bonus terms the reward lies in [0, 1] (the tracking tasks: ending an episode early
  never pays); a cost term makes it negative where the task says so (down to
  -sum(w_c)), and a bonus is paid (w_b) in the step a given termination fires (e.g.
  reaching the goal), so the reward lies in [-sum(w_c), 1 + sum(w_b)];
- status = the number (from 1) of the first termination term that returns True; a
  "success" termination sets ``info["is_success"]``.

A term's weight and parameters are numbers, or :class:`Setting` declarations: the task
that lists the term then has that setting as a field (``<term>_weight``,
``<term>_<param>`` unless named otherwise), with its check, doc and episode flag, and
binds the number when it builds its terms (:meth:`Term.bind`); :class:`TaskValue` reads an
existing task setting instead. So a new term, with its settings, is one declaration.

The names, units and decoders of the terms are the single definition behind the
observation layout, ``info`` keys, the MDP tables and the agents' decoding.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Iterator, Mapping
from typing import Any

import numpy as np

from diffdrive_gym.engine.settings import FRACTION, NONNEGATIVE, POSITIVE, SettingSpec
from diffdrive_gym.validation import FrozenMapping, finite_number

Decoder = Callable[[float, Mapping[str, float], float, float], float]
"""decode(value, params, speed_scale, wheel_radius) -> the quantity in SI units."""

REWARD_KINDS = ("gate", "sum", "penalty", "cost", "bonus")
TERMINATION_KINDS = ("failure", "success")
OBSERVATION_BOUND = 10.0
"""Every observation component is clipped to [-10, 10]; in normal driving |.| < ~2."""

TermParams = FrozenMapping
"""A term's own settings: an immutable, hashable, ordered mapping name -> float."""


@dataclasses.dataclass(frozen=True)
class Setting:
    """A term's weight or parameter that is a setting of every task listing the term.

    Attributes:
        default: its default value.
        doc: one line for the Arguments table.
        check: the check (:mod:`diffdrive_gym.engine.settings`), default > 0.
        unit: the unit of its values.
        episode: whether it may change between episodes (default True: term settings
            are read from the term-settings row each step).
        field: the task field's name; default ``<term>_weight`` / ``<term>_<param>``.
    """

    default: float
    doc: str
    check: Callable[[str, Any], Any] = POSITIVE
    unit: str = ""
    episode: bool = True
    field: str | None = None

    def spec(self) -> SettingSpec:
        return SettingSpec(self.doc, self.check, self.unit, self.episode)


@dataclasses.dataclass(frozen=True)
class TaskValue:
    """A term parameter read from the task setting ``field`` (declared elsewhere)."""

    field: str


def _declared(value: Any) -> bool:
    return isinstance(value, (Setting, TaskValue))


def _check_term(term: Any) -> None:
    if not (isinstance(term.name, str) and term.name.isidentifier()):
        raise ValueError(f"a term's name must be an identifier, got {term.name!r}")
    if term.function is not None and not hasattr(term.function, "__kernel_signature__"):
        raise ValueError(f"term {term.name!r}: function must be marked with @kernel")
    if not isinstance(term.params, Mapping):
        raise ValueError(f"term {term.name!r}: params must be a mapping name -> number, "
                         f"got {term.params!r}")
    params = {key: value if _declared(value) else
              finite_number(f"{term.name}.params[{key!r}]", value)
              for key, value in term.params.items()}
    object.__setattr__(term, "params", TermParams(params))


class Term:
    """What the three kinds of term share: declared settings and binding them."""

    name: str
    params: Mapping[str, Any]

    def _declarations(self) -> Iterator[tuple[str, str, Any]]:
        """(attribute, key, value) of every weight and parameter."""
        for key, value in self.params.items():
            yield "params", key, value

    def _field_name(self, attribute: str, key: str, declared: Setting) -> str:
        if declared.field:
            return declared.field
        return f"{self.name}_weight" if attribute == "weight" else f"{self.name}_{key}"

    def settings(self) -> Iterator[tuple[str, Setting]]:
        """(task field name, declaration) of each setting this term declares."""
        for attribute, key, value in self._declarations():
            if isinstance(value, Setting):
                yield self._field_name(attribute, key, value), value

    def fields_read(self) -> Iterator[tuple[str, str, str]]:
        """(attribute, key, task field) of every weight and parameter read from the task."""
        for attribute, key, value in self._declarations():
            if isinstance(value, Setting):
                yield attribute, key, self._field_name(attribute, key, value)
            elif isinstance(value, TaskValue):
                yield attribute, key, value.field

    @property
    def is_bound(self) -> bool:
        return not any(True for _ in self.fields_read())

    def bind(self, values: Mapping[str, Any]):
        """This term with every declared weight and parameter replaced by its value in
        ``values`` (the task's settings by field name)."""
        params = dict(self.params)
        changes: dict[str, Any] = {}
        for attribute, key, field in self.fields_read():
            if attribute == "weight":
                changes["weight"] = values[field]
            else:
                params[key] = values[field]
        return dataclasses.replace(self, params=TermParams(params), **changes)


@dataclasses.dataclass(frozen=True)
class ObservationTerm(Term):
    """One observation component.

    Attributes:
        name: the component's name (``observation_names``), an identifier.
        function: ``@kernel`` term function returning the scaled value.
        params: the function's own settings, by name, in argument order.
        unit: what the value means, for the MDP table (e.g. "e / 0.5 m"); ``{field:g}``
            placeholders are filled with the task's settings.
        decode: the inverse of the scaling, ``decode(value, params, speed_scale, r)`` -> SI.
    """

    name: str
    function: Callable
    params: Mapping[str, Any] = dataclasses.field(default_factory=TermParams)
    unit: str = "-"
    decode: Decoder | None = None

    def __post_init__(self) -> None:
        _check_term(self)

    def bind(self, values: Mapping[str, Any]) -> ObservationTerm:
        bound = super().bind(values)
        return dataclasses.replace(bound, unit=self.unit.format(**values))


@dataclasses.dataclass(frozen=True)
class RewardTerm(Term):
    """One factor or summand of the reward (see the module docstring).

    Attributes:
        name: the term's name (``info["reward_<name>"]`` holds its value), an identifier.
        function: ``@kernel`` term function returning its value, in [0, 1]; None for a
            "bonus" (its value is 1 in the step it is paid, else 0).
        weight: "sum": the summand's weight (>= 0; the sum terms' weights add up to at
            most 1); "penalty": w in (1 - w value), in [0, 1]; "cost": w >= 0 in
            - w value; "bonus": the amount paid, >= 0; "gate" terms take weight 1.
        kind: "gate", "sum", "penalty", "cost" or "bonus".
        params: the function's own settings, by name, in argument order.
        on: "bonus" terms only: the termination term whose firing pays the bonus (the
            term's value is then 1, else 0).
        optional: the term exists only while its weight is > 0 when the env is made (a
            weight of 0 means "no such term": no cost, no info key).
    """

    name: str
    function: Callable | None
    weight: Any = 1.0
    kind: str = "sum"
    params: Mapping[str, Any] = dataclasses.field(default_factory=TermParams)
    on: str | None = None
    optional: bool = False

    def __post_init__(self) -> None:
        _check_term(self)
        if self.kind not in REWARD_KINDS:
            raise ValueError(f"reward term {self.name!r}: kind must be one of {REWARD_KINDS}, "
                             f"got {self.kind!r}")
        if (self.kind == "bonus") != (self.function is None) or \
                (self.kind == "bonus") != (self.on is not None):
            raise ValueError(f"reward term {self.name!r}: a bonus names the termination that "
                             "pays it (on=) and has no function; other kinds have a function")
        if not _declared(self.weight):
            object.__setattr__(self, "weight", check_weight(self.name, self.kind, self.weight))

    def _declarations(self) -> Iterator[tuple[str, str, Any]]:
        yield "weight", "weight", self.weight
        yield from super()._declarations()



def check_weight(name: str, kind: str, weight: Any) -> float:
    """A reward term's weight, checked for its kind."""
    weight = finite_number(f"{name}.weight", weight)
    if kind == "gate" and weight != 1.0:
        raise ValueError(f"reward term {name!r}: a gate's weight is 1, got {weight!r}")
    if kind == "penalty" and not 0.0 <= weight <= 1.0:
        raise ValueError(f"reward term {name!r}: weight must be in [0, 1], got {weight!r}")
    if weight < 0.0:
        raise ValueError(f"reward term {name!r}: weight must be >= 0, got {weight!r}")
    return weight


WEIGHT_CHECKS = {"sum": NONNEGATIVE, "penalty": FRACTION, "cost": NONNEGATIVE,
                 "bonus": NONNEGATIVE}
"""The check a declared weight of each kind takes (``Setting(check=...)``)."""


@dataclasses.dataclass(frozen=True)
class TerminationTerm(Term):
    """One reason to end an episode: the function returns True to terminate.

    Attributes:
        name: the reason's name (``termination_reasons``), an identifier.
        function: ``@kernel`` term function returning a bool.
        params: the function's own settings, by name, in argument order.
        kind: "failure" (default) or "success" (the goal is reached: ``info["is_success"]``
            is True in the step it fires).
    """

    name: str
    function: Callable
    params: Mapping[str, Any] = dataclasses.field(default_factory=TermParams)
    kind: str = "failure"

    def __post_init__(self) -> None:
        _check_term(self)
        if self.kind not in TERMINATION_KINDS:
            raise ValueError(f"termination term {self.name!r}: kind must be one of "
                             f"{TERMINATION_KINDS}, got {self.kind!r}")


def scaled(value: float, params: Mapping[str, float], speed_scale: float, r: float) -> float:
    """Decoder of a term ``quantity / scale``."""
    return value * params["scale"]


def unscaled(value: float, params: Mapping[str, float], speed_scale: float, r: float) -> float:
    """Decoder of a term that is the quantity itself."""
    return value


def relative_speed(value: float, params: Mapping[str, float], speed_scale: float,
                   r: float) -> float:
    """Decoder of ``(v - v_ref) / v_ref`` (speed_scale = v_ref): v in m/s."""
    return (1.0 + value) * speed_scale


def wheel_rate(value: float, params: Mapping[str, float], speed_scale: float, r: float) -> float:
    """Decoder of ``phi' / (speed_scale / r)``: phi' in rad/s."""
    return value * (speed_scale / r)


def check_observation(obs: Any, n_observations: int) -> np.ndarray:
    """``obs`` as float64 (n_observations,), or ValueError for another shape or non-finite."""
    try:
        array = np.asarray(obs, dtype=np.float64)
    except (TypeError, ValueError):
        array = np.full(n_observations + 1, np.nan)
    if array.shape != (n_observations,) or not np.all(np.isfinite(array)):
        raise ValueError(
            f"obs must be the single env's observation, {n_observations} finite numbers, "
            f"got {obs!r}"
        )
    return array


def check_observations(obs: Any, n_observations: int, name: str = "obs"
                       ) -> tuple[np.ndarray, bool]:
    """``obs`` as float64 (n, n_observations) and whether it was one observation
    (n_observations,) rather than a batch (a vector env's, one row per robot);
    ValueError naming ``name`` for another shape or a non-finite value."""
    try:
        array = np.asarray(obs, dtype=np.float64)
    except (TypeError, ValueError):
        array = np.full(n_observations + 1, np.nan)
    single = array.ndim == 1
    if (array.shape[-1:] != (n_observations,) or array.ndim not in (1, 2)
            or not array.size or not np.all(np.isfinite(array))):
        raise ValueError(f"{name} must be {n_observations} finite numbers or a batch "
                         f"(n, {n_observations}) of them, got {obs!r}")
    return (array[None] if single else array), single


def measurement_row(measurement: Any, j: int) -> Any:
    """Row j of a decoded batch (a decoder's measurement dataclass whose fields carry a
    leading row axis), as one observation's: numbers as floats, (n, k) arrays as (k,),
    ``values`` by name, a (distances, readings (n, k)) pair as (distances, readings[j]),
    None kept."""
    fields = {}
    for field in dataclasses.fields(measurement):
        value = getattr(measurement, field.name)
        if isinstance(value, dict):
            value = {name: float(v[j]) for name, v in value.items()}
        elif isinstance(value, tuple):
            value = (value[0], value[1][j])
        elif value is not None:
            value = value[j] if value.ndim > 1 else float(value[j])
        fields[field.name] = value
    return type(measurement)(**fields)


def column_pairs(first: np.ndarray, second: np.ndarray) -> np.ndarray:
    """Columns (n,) and (n,) side by side: (n, 2) (``np.stack`` costs more per call)."""
    out = np.empty((len(first), 2))
    out[:, 0] = first
    out[:, 1] = second
    return out


def wheel_rate_per_scale(value: float, params: Mapping[str, float], speed_scale: float,
                         r: float) -> float:
    """Decoder of ``phi' / (scale / r)`` with the term's own ``scale`` (m/s): phi' in rad/s."""
    return value * (params["scale"] / r)
