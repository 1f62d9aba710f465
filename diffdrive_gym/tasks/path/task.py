"""The path-following task: a smooth curved path instead of the line.

Everything but the reference is the line task's
(:class:`~diffdrive_gym.tasks.tracking.task.TrackingTask`): the same motor mismatch, start
spread, reward and terminations, measured against the path
(:mod:`diffdrive_gym.tasks.path.geometry`), plus a preview of the path's curvature so a
memoryless policy can steer into a turn before it reaches it.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any, ClassVar

import numpy as np

from diffdrive_gym.engine.reference import Reference
from diffdrive_gym.engine.slots import (
    ERR_CROSS_TRACK,
    ERR_CURVATURE,
    ERR_HEADING,
    ERR_PREVIEW_0,
    ERR_PREVIEW_1,
    ERR_PREVIEW_2,
    ERR_PROGRESS,
    MEM_PROGRESS_ORIGIN,
    MEM_REFERENCE_INDEX,
    MEM_REFERENCE_STARTED,
)
from diffdrive_gym.engine.terms import ObservationTerm, scaled
from diffdrive_gym.simulation.codegen import kernel
from diffdrive_gym.simulation.layout import S_THETA, S_X, S_Y
from diffdrive_gym.tasks.path import geometry as paths
from diffdrive_gym.tasks.path.geometry import curvature_at, global_nearest_index, path_errors
from diffdrive_gym.tasks.tracking.task import TrackingTask
from diffdrive_gym.validation import positive_number

assert (paths.PATH_CROSS_TRACK, paths.PATH_HEADING_ERROR, paths.PATH_PROGRESS) == \
    (ERR_CROSS_TRACK, ERR_HEADING, ERR_PROGRESS), "path_errors writes the errors row directly"

PREVIEW_DISTANCES = (1.0, 2.0, 4.0)
"""m ahead of the robot's projection where the curvature preview is read (0.5, 1 and 2 s
at v_ref = 2 m/s)."""
PATH_DS = 0.1
"""m, arc-length spacing of the path samples (errors within about 1e-4 m of the exact
curve; see :mod:`diffdrive_gym.tasks.path.geometry`)."""


@kernel()
def path_reference_errors(s, p, geometry, memory, errors):
    """Errors against the packed path ``geometry``, searched near the last match (O(1)).
    The first call after a reset starts at the path's first segment when the robot was
    placed relative to it (MEM_REFERENCE_INDEX 0; a global search could match another
    branch of a self-crossing path there), or searches the whole path for a pose given
    by the reset option (MEM_REFERENCE_INDEX -1)."""
    start = int(memory[MEM_REFERENCE_INDEX])
    if memory[MEM_REFERENCE_STARTED] == 0.0 and start < 0:
        start = global_nearest_index(geometry, s[S_X], s[S_Y])
    index = path_errors(geometry, s[S_X], s[S_Y], s[S_THETA], start, errors)
    along = errors[ERR_PROGRESS]
    if memory[MEM_REFERENCE_STARTED] == 0.0:
        memory[MEM_PROGRESS_ORIGIN] = along
        memory[MEM_REFERENCE_STARTED] = 1.0
    memory[MEM_REFERENCE_INDEX] = index
    errors[ERR_PROGRESS] = along - memory[MEM_PROGRESS_ORIGIN]
    errors[ERR_CURVATURE] = curvature_at(geometry, along)
    errors[ERR_PREVIEW_0] = curvature_at(geometry, along + PREVIEW_DISTANCE_0)
    errors[ERR_PREVIEW_1] = curvature_at(geometry, along + PREVIEW_DISTANCE_1)
    errors[ERR_PREVIEW_2] = curvature_at(geometry, along + PREVIEW_DISTANCE_2)


PREVIEW_DISTANCE_0, PREVIEW_DISTANCE_1, PREVIEW_DISTANCE_2 = PREVIEW_DISTANCES
CURVATURE_OBSERVATIONS: tuple[tuple[str, int, float], ...] = (
    ("curvature", ERR_CURVATURE, 0.0),
    ("curvature_ahead_1", ERR_PREVIEW_0, PREVIEW_DISTANCE_0),
    ("curvature_ahead_2", ERR_PREVIEW_1, PREVIEW_DISTANCE_1),
    ("curvature_ahead_4", ERR_PREVIEW_2, PREVIEW_DISTANCE_2),
)
"""(observation name, errors slot, m ahead of the robot's foot point) of the curvature
observations: the terms below and the agents' decoding read this one table."""

PATH = Reference(
    "path", path_reference_errors, paths.PATH_KERNELS,
    {**paths.PATH_CONSTANTS,
     **{f"PREVIEW_DISTANCE_{k}": d for k, d in enumerate(PREVIEW_DISTANCES)}},
    geometry_length=0,  # set per task from its capacity (PathTask.reference)
)


@kernel()
def curvature_reading(s, p, settings, errors, memory, action, slot, scale):
    """The path's curvature in errors slot ``slot`` (ERR_CURVATURE: at the robot,
    ERR_PREVIEW_k: ahead) / scale (1/m / 1/m), left turn > 0."""
    return errors[int(slot)] / scale


@dataclasses.dataclass(frozen=True)
class PathTask(TrackingTask):
    """Follow a smooth curved path at ``v_ref``; see
    :class:`~diffdrive_gym.tasks.tracking.task.TrackingTask` for the rest.

    Attributes:
        max_curvature: 1/m, bound of the random paths' curvature (default 0.3: radius
            >= 3.3 m; at v_ref = 2 m/s the outer wheel then needs about 16 V of 24).
        path_length: m, length of each episode's random path (80 m: more than a robot at
            full voltage, 3.6 m/s, drives in 20 s); an open path continues straight past
            its end.
        max_path_length: m, the longest path a reset option may give (sets the memory
            per robot: 32 bytes per 0.1 m).

    Reset option ``"path"``: (n, 2) waypoints (n >= 2, finite, consecutive points
    distinct). The robot follows the C2 cubic spline through them (chord-length
    parametrised; a closed loop if the last point equals the first), resampled every
    0.1 m and extended straight along its end tangent to ``path_length`` if shorter
    (:func:`diffdrive_gym.tasks.path.geometry.path_from_waypoints`). The robot starts at the first
    waypoint, offset and turned as ``start_offset`` / ``start_heading`` draw (or at
    ``initial_pose``). ``diffdrive_gym.tasks.path.geometry`` has circle, figure-eight and sine-lane
    waypoints.
    """

    max_curvature: float = 0.3
    path_length: float = 80.0
    max_path_length: float = 120.0

    EPISODE_SETTINGS: ClassVar[tuple[str, ...]] = (
        *TrackingTask.EPISODE_SETTINGS, "max_curvature", "path_length")
    RESET_OPTIONS: ClassVar[tuple[str, ...]] = (*TrackingTask.RESET_OPTIONS, "path")

    def __post_init__(self) -> None:
        super().__post_init__()
        for name in ("max_curvature", "path_length", "max_path_length"):
            self._set(name, positive_number(name, getattr(self, name)))
        if self.path_length > self.max_path_length:
            raise ValueError(f"path_length must be <= max_path_length={self.max_path_length}, "
                             f"got {self.path_length!r}")

    @property
    def capacity(self) -> int:
        """Samples per robot's path row."""
        return paths.capacity_for(self.max_path_length, PATH_DS)

    @property
    def reference(self) -> Reference:  # type: ignore[override]
        return dataclasses.replace(PATH, geometry_length=paths.row_length(self.capacity))

    def own_observation_terms(self) -> tuple[ObservationTerm, ...]:
        """The line task's observation, then the path's curvature here and ahead."""
        unit = f"k / {self.max_curvature:g} 1/m"
        preview = tuple(
            ObservationTerm(name, curvature_reading,
                            {"slot": slot, "scale": self.max_curvature},
                            f"{unit}, " + (f"{ahead:g} m ahead" if ahead else "at the robot"),
                            scaled)
            for name, slot, ahead in CURVATURE_OBSERVATIONS)
        return (*super().own_observation_terms(), *preview)

    def check_options(self, options: Mapping[str, Any] | None) -> dict[str, Any]:
        checked = super().check_options(
            {k: v for k, v in (options or {}).items() if k != "path"} if options else options)
        if options and "path" in options:
            waypoints = paths.check_waypoints(options["path"], "options['path']")
            path = paths.path_from_waypoints(waypoints, PATH_DS, min_length=self.path_length)
            if path.n > self.capacity:
                raise ValueError(f"options['path'] is {path.length:.1f} m long; at most "
                                 f"max_path_length={self.max_path_length} m fits")
            checked["path"] = path
        return checked

    def new_geometry(self, rng: np.random.Generator, options: Mapping[str, Any]) -> np.ndarray:
        path = options.get("path")
        if path is None:
            path = paths.random_path(rng, self.path_length, self.max_curvature, PATH_DS)
        return paths.pack(path, self.capacity)

    def start_pose(self, geometry: np.ndarray, offset: float, heading: float) -> np.ndarray:
        x, y, tangent = path_start(geometry)
        return np.array([x - offset * math.sin(tangent), y + offset * math.cos(tangent),
                         tangent + heading])

    def drawing(self, geometry: np.ndarray) -> dict[str, Any]:
        return {"path_points": path_points(geometry)}


def path_start(geometry: np.ndarray) -> tuple[float, float, float]:
    """(x, y, tangent heading) of a packed path's first sample."""
    capacity = int(geometry[paths.PATH_CAPACITY])
    at = paths.PATH_HEADER
    return (float(geometry[at + paths.PATH_X * capacity]),
            float(geometry[at + paths.PATH_Y * capacity]),
            float(geometry[at + paths.PATH_HEADING * capacity]))


def path_points(geometry: np.ndarray) -> np.ndarray:
    """The samples (n, 2) m of a packed path (for drawing and plots)."""
    n, capacity = int(geometry[paths.PATH_N]), int(geometry[paths.PATH_CAPACITY])
    x0 = paths.PATH_HEADER + paths.PATH_X * capacity
    y0 = paths.PATH_HEADER + paths.PATH_Y * capacity
    return np.column_stack([geometry[x0:x0 + n], geometry[y0:y0 + n]])

