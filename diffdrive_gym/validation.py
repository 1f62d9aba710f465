"""Checks for user input shared by every layer: each failure is a ValueError that names
the offending field and what it may be."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterator, Mapping
from typing import Any, TypeVar

import numpy as np

T = TypeVar("T")


def is_real(value: Any) -> bool:
    """A Python or numpy real number (bool excluded)."""
    return isinstance(value, (int, float, np.floating, np.integer)) and not isinstance(value, bool)


def finite_number(name: str, value: Any) -> float:
    """``value`` as a float if it is a finite real number, else ValueError naming ``name``."""
    if not (is_real(value) and math.isfinite(value)):
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    return float(value)


def positive_number(name: str, value: Any) -> float:
    """``value`` as a float if it is a finite number > 0, else ValueError naming ``name``."""
    if not (is_real(value) and math.isfinite(value) and value > 0):
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
    return float(value)


def check_fields(instance: Any, finite_only: tuple[str, ...] = ()) -> None:
    """Validate every field of a frozen dataclass in place, as a float: finite and > 0,
    or only finite for the fields named in ``finite_only``. Call from __post_init__."""
    for field in dataclasses.fields(instance):
        name = f"{type(instance).__name__}.{field.name}"
        value = getattr(instance, field.name)
        check = finite_number if field.name in finite_only else positive_number
        object.__setattr__(instance, field.name, check(name, value))


def coerce_dataclass(cls: type[T], value: T | Mapping[str, Any] | None, name: str) -> T:
    """An instance of the dataclass ``cls``: ``value`` itself, ``cls(**value)`` for a
    mapping of its fields, or ``cls()`` for None. Unknown fields and other types raise
    ValueError naming ``name`` and the allowed fields."""
    if value is None:
        return cls()
    if isinstance(value, cls):
        return value
    fields = [field.name for field in dataclasses.fields(cls)]
    if isinstance(value, Mapping):
        unknown = sorted(map(str, set(value) - set(fields)))
        if unknown:
            raise ValueError(f"{name} has unknown field(s) {unknown}; allowed: {fields}")
        return cls(**value)
    raise ValueError(f"{name} must be a {cls.__name__}, a dict of its fields {fields} or None, "
                     f"got {type(value).__name__}")


def finite_vector(name: str, value: Any, length: int) -> np.ndarray:
    """``value`` as float64 (length,) if it is that many finite numbers, else ValueError."""
    try:
        vector = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        vector = np.full(length + 1, np.nan)
    if vector.shape != (length,) or not np.all(np.isfinite(vector)):
        raise ValueError(f"{name} must be {length} finite numbers, got {value!r}")
    return vector


def nonnegative_integer(name: str, value: Any) -> int:
    """``value`` as an int if it is an integer >= 0 (bool excluded), else ValueError."""
    return positive_integer(name, value, minimum=0)


def positive_integer(name: str, value: Any, minimum: int = 1) -> int:
    """``value`` as an int if it is an integer >= ``minimum`` (bool excluded), else ValueError."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(value)


class FrozenMapping(Mapping[str, Any]):
    """An immutable, hashable, ordered mapping (for settings held by frozen dataclasses)."""

    def __init__(self, items: Mapping[str, Any] | None = None) -> None:
        self._items = dict(items or {})

    def __getitem__(self, key: str) -> Any:
        return self._items[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self._items)

    def __len__(self) -> int:
        return len(self._items)

    def __hash__(self) -> int:
        return hash(tuple(self._items.items()))

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Mapping) and list(self.items()) == list(other.items())

    def __repr__(self) -> str:
        return repr(self._items)
