"""Reference geometries: what "the error" means for a task.

A reference owns one float64 row of geometry per robot (``geometry_length`` numbers) and
an ``errors`` kernel

    errors(s, p, geometry, memory, errors) -> None

that writes the cross-track error, heading error, progress and curvature slots of
``errors`` (``slots.ERR_*``; the forward speed is filled by the step itself) and may keep
a search index in ``memory[MEM_REFERENCE_INDEX]``. On the Python side it makes each
episode's geometry row and places the start pose relative to it.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping

from diffdrive_gym.simulation.codegen import kernel


@kernel()
def wrap_angle(angle):
    """The angle in [-pi, pi)."""
    return angle - 2.0 * math.pi * math.floor((angle + math.pi) / (2.0 * math.pi))


@dataclasses.dataclass(frozen=True)
class Reference:
    """A reference geometry.

    Attributes:
        name: "line", "path", ...
        errors: the ``@kernel`` errors function (see the module docstring).
        helpers: other ``@kernel`` functions ``errors`` calls.
        constants: named integer offsets the kernels use (emitted by codegen).
        geometry_length: numbers per robot in the geometry row.
    """

    name: str
    errors: Callable
    helpers: tuple[Callable, ...]
    constants: Mapping[str, int]
    geometry_length: int


