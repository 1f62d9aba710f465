"""Task settings, each declared once: a dataclass field with its check, its allowed range,
whether it may change between episodes, its unit and a one-line doc.

A task's settings are the fields of its frozen dataclass, made with :func:`setting`::

    v_ref: float = setting(2.0, "target forward speed", POSITIVE, unit="m/s", episode=True)

Everything that needs to know about a setting reads its :class:`SettingSpec`
(``dataclasses.fields(task)[k].metadata["setting"]``): validation (the task's
``__post_init__`` runs each check), the episode-mutable set
(``Task.EPISODE_SETTINGS``), the Arguments table of the MDP docs
(:func:`diffdrive_gym.engine.docs.settings_table`). A term declares the settings it
reads the same way (:class:`~diffdrive_gym.engine.terms.Setting`), and the task gains
them as fields.

A check is a callable ``check(name, value) -> value`` that returns the value in its
canonical form (floats, tuples) or raises ValueError naming ``name`` and what is allowed;
its ``allowed`` attribute says the same for the docs.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from diffdrive_gym.validation import FrozenMapping, is_real


@dataclasses.dataclass(frozen=True)
class SettingSpec:
    """What a setting is: its check, its doc, and whether it may change between episodes.

    Attributes:
        doc: one line, what the setting does.
        check: ``check(name, value) -> canonical value`` (ValueError naming ``name``).
        unit: the unit of its values ("m", "rad", "" for none).
        episode: True if it may change between episodes (``set_attr``); else it is fixed
            when the env is made (it decides the compiled step, a space or the substeps).
    """

    doc: str
    check: Callable[[str, Any], Any]
    unit: str = ""
    episode: bool = False

    @property
    def allowed(self) -> str:
        """The allowed values, as the docs print them."""
        return getattr(self.check, "allowed", "")


def setting(default: Any, doc: str, check: Callable[[str, Any], Any], *, unit: str = "",
            episode: bool = False) -> Any:
    """A dataclass field that is a task setting (see the module docstring). Mutable
    defaults (dicts) become an immutable
    :class:`~diffdrive_gym.validation.FrozenMapping`."""
    spec = SettingSpec(doc, check, unit, episode)
    if isinstance(default, Mapping):
        frozen = FrozenMapping(default)
        return dataclasses.field(default_factory=lambda: frozen, metadata={"setting": spec})
    return dataclasses.field(default=default, metadata={"setting": spec})


def spec_of(field: dataclasses.Field) -> SettingSpec | None:
    """The field's setting spec, or None for a field that is not a setting."""
    return field.metadata.get("setting")


# Checks ------------------------------------------------------------------------------------


def _interval(lo: float | None, hi: float | None, lo_open: bool, hi_open: bool) -> str:
    if lo is not None and hi is not None:
        return f"in {'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}"
    if lo is not None:
        return f"{'>' if lo_open else '>='} {lo:g}"
    if hi is not None:
        return f"{'<' if hi_open else '<='} {hi:g}"
    return ""


@dataclasses.dataclass(frozen=True)
class Number:
    """A finite real number (bool excluded) within optional bounds, as a float."""

    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    hi_open: bool = False

    @property
    def allowed(self) -> str:
        return _interval(self.lo, self.hi, self.lo_open, self.hi_open) or "finite"

    def _inside(self, value: float) -> bool:
        if self.lo is not None and (value <= self.lo if self.lo_open else value < self.lo):
            return False
        return not (self.hi is not None
                    and (value >= self.hi if self.hi_open else value > self.hi))

    def __call__(self, name: str, value: Any) -> float:
        interval = _interval(self.lo, self.hi, self.lo_open, self.hi_open)
        positive = interval == "> 0"
        if not (is_real(value) and math.isfinite(value)):
            suffix = f" {interval}" if interval else ""
            raise ValueError(f"{name} must be a finite number{suffix}, got {value!r}")
        if not self._inside(value):
            raise ValueError(f"{name} must be {'a finite number ' if positive else ''}"
                             f"{interval}, got {value!r}")
        return float(value)


@dataclasses.dataclass(frozen=True)
class Integer:
    """An integer (bool excluded) in [lo, hi], as an int."""

    lo: int = 0
    hi: int | None = None

    @property
    def allowed(self) -> str:
        return f"integer {_interval(self.lo, self.hi, False, False)}"

    def __call__(self, name: str, value: Any) -> int:
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) \
                or value < self.lo or (self.hi is not None and value > self.hi):
            raise ValueError(f"{name} must be an {self.allowed}, got {value!r}")
        return int(value)


def _as_tuple(name: str, value: Any, length: int, form: str) -> tuple:
    if not isinstance(value, (tuple, list, np.ndarray)) or len(value) != length:
        raise ValueError(f"{name} must be {form}, got {value!r}")
    return tuple(value)


@dataclasses.dataclass(frozen=True)
class Range:
    """(lo, hi) with lo <= hi, each checked by ``bound``."""

    bound: Number = Number(0.0, lo_open=True)

    @property
    def allowed(self) -> str:
        return f"(lo, hi), lo <= hi, each {self.bound.allowed}"

    def __call__(self, name: str, value: Any) -> tuple[float, float]:
        lo, hi = (self.bound(name, b) for b in _as_tuple(name, value, 2, "(lo, hi)"))
        if lo > hi:
            raise ValueError(f"{name} must have lo <= hi, got {value!r}")
        return lo, hi


@dataclasses.dataclass(frozen=True)
class Vector:
    """``length`` finite numbers, as a tuple of floats."""

    length: int = 2

    @property
    def allowed(self) -> str:
        return f"{self.length} finite numbers"

    def __call__(self, name: str, value: Any) -> tuple[float, ...]:
        try:
            vector = np.asarray(value, dtype=np.float64)
        except (TypeError, ValueError):
            vector = np.full(self.length + 1, np.nan)
        if vector.shape != (self.length,) or not np.all(np.isfinite(vector)):
            raise ValueError(f"{name} must be {self.length} finite numbers, got {value!r}")
        return tuple(float(v) for v in vector)


@dataclasses.dataclass(frozen=True)
class OneOf:
    """One of the given values."""

    choices: tuple[Any, ...]

    @property
    def allowed(self) -> str:
        return "one of " + ", ".join(repr(c) for c in self.choices)

    def __call__(self, name: str, value: Any) -> Any:
        if not any(value == choice and type(value) is type(choice) for choice in self.choices):
            raise ValueError(f"{name} must be {self.allowed}, got {value!r}")
        return value


@dataclasses.dataclass(frozen=True)
class IntegerOrRange:
    """An integer k in [lo, hi], or (a, b) with lo <= a <= b <= hi drawn per episode."""

    lo: int = 0
    hi: int = 100

    @property
    def allowed(self) -> str:
        return f"an integer in [{self.lo}, {self.hi}] or (lo, hi) of them"

    def __call__(self, name: str, value: Any) -> int | tuple[int, int]:
        integer = Integer(self.lo, self.hi)
        if isinstance(value, (tuple, list)):
            if len(value) != 2:
                raise ValueError(f"{name} must be {self.allowed}, got {value!r}")
            lo, hi = (integer(name, v) for v in value)
            if lo > hi:
                raise ValueError(f"{name} must have lo <= hi, got {value!r}")
            return lo, hi
        try:
            return integer(name, value)
        except ValueError:
            raise ValueError(f"{name} must be {self.allowed}, got {value!r}") from None


def known_keys(name: str, value: Any, keys: tuple[str, ...], what: str, form: str,
               allowed: str = "allowed") -> None:
    """ValueError naming ``name`` unless ``value`` is a mapping whose keys are in ``keys``."""
    if not isinstance(value, Mapping):
        raise ValueError(f"{name} must be a dict {form}, got {value!r}")
    unknown = sorted(map(str, set(value) - set(keys)))
    if unknown:
        raise ValueError(f"{name} has unknown {what} {unknown}; {allowed}: {list(keys)}")


@dataclasses.dataclass(frozen=True)
class StandardDeviations:
    """``{quantity: std}`` for the quantities in ``units`` (name -> unit), each >= 0."""

    units: Mapping[str, str]

    @property
    def allowed(self) -> str:
        return "{" + ", ".join(f"{k!r}: std {u}" for k, u in self.units.items()) + "}, >= 0"

    def __call__(self, name: str, value: Any) -> FrozenMapping:
        known_keys(name, value, tuple(self.units), "quantities", "{quantity: std}",
                   "measured quantities")
        checked = {}
        for key, unit in self.units.items():
            if key in value:
                std = Number()(f"{name}[{key!r}]", value[key])
                if std < 0:
                    raise ValueError(f"{name}[{key!r}] must be >= 0 (a standard deviation in "
                                     f"{unit}), got {std!r}")
                checked[key] = std
        return FrozenMapping(checked)


@dataclasses.dataclass(frozen=True)
class Items:
    """A tuple of instances of ``cls`` (any sequence of them is accepted)."""

    cls: type

    @property
    def allowed(self) -> str:
        return f"a sequence of {self.cls.__name__}"

    def __call__(self, name: str, value: Any) -> tuple:
        if isinstance(value, (str, bytes, Mapping)) or not hasattr(value, "__iter__"):
            raise ValueError(f"{name} must be a sequence of {self.cls.__name__} (e.g. (), or "
                             f"a tuple of them), got {value!r}")
        items = tuple(value)
        if not all(isinstance(item, self.cls) for item in items):
            raise ValueError(f"{name} must be a sequence of {self.cls.__name__}, got {value!r}")
        return items


POSITIVE = Number(0.0, lo_open=True)
"""> 0, finite."""
NONNEGATIVE = Number(0.0)
""">= 0, finite."""
FRACTION = Number(0.0, 1.0)
"""In [0, 1]."""
FINITE = Number()
"""Any finite number."""
