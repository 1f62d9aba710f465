"""The path-following task: a smooth curved path instead of the line.

Everything but the reference is the line task's
(:class:`~diffdrive_gym.tasks.tracking.task.TrackingTask`): the same motor mismatch, start
spread, reward and terminations, measured against the path
(:mod:`diffdrive_gym.tasks.path.geometry`), plus a preview of the path's curvature so a
memoryless policy can steer into a turn before it reaches it.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any, ClassVar

import numpy as np

from diffdrive_gym.engine.geometry import Geometry
from diffdrive_gym.engine.settings import POSITIVE, setting
from diffdrive_gym.engine.shapes import Polyline
from diffdrive_gym.engine.task import MemorySlot, Quantity, task_dataclass
from diffdrive_gym.engine.terms import ObservationTerm, TaskValue, scaled
from diffdrive_gym.simulation.codegen import kernel
from diffdrive_gym.simulation.layout import S_THETA, S_X, S_Y
from diffdrive_gym.tasks.path import geometry as paths
from diffdrive_gym.tasks.path.geometry import curvature_at, global_nearest_index, path_errors
from diffdrive_gym.tasks.tracking import quantities as tracking
from diffdrive_gym.tasks.tracking.task import TrackingTask

PREVIEW_DISTANCES = (1.0, 2.0, 4.0)
"""m ahead of the robot's projection where the curvature preview is read (0.5, 1 and 2 s
at v_ref = 2 m/s)."""
PATH_DS = 0.1
"""m, arc-length spacing of the path samples (errors within about 1e-4 m of the exact
curve; see :mod:`diffdrive_gym.tasks.path.geometry`)."""

QUANTITIES = (
    *tracking.QUANTITIES,
    Quantity("curvature", "1/m", "the path's curvature at the robot's foot point, left > 0",
             info=False),
    *(Quantity(f"curvature_ahead_{d:g}", "1/m", f"the path's curvature {d:g} m ahead",
               info=False) for d in PREVIEW_DISTANCES),
)
QTY_CURVATURE, QTY_CURVATURE_AHEAD_1, QTY_CURVATURE_AHEAD_2, QTY_CURVATURE_AHEAD_4 = \
    range(len(tracking.QUANTITIES), len(QUANTITIES))
MEMORY = (
    *tracking.MEMORY,
    MemorySlot("reference_index", "-", "the path segment matched in the last step (-1: "
               "search the whole path, for a pose given by the reset option)"),
    MemorySlot("reference_started", "-", "1 once the path has matched the robot"),
    MemorySlot("progress_origin", "m", "the arc length of the first match"),
)
MEM_REFERENCE_INDEX, MEM_REFERENCE_STARTED, MEM_PROGRESS_ORIGIN = range(
    tracking.MEM_CROSS_TRACK_INTEGRAL + 1, tracking.MEM_CROSS_TRACK_INTEGRAL + 4)

assert (paths.PATH_CROSS_TRACK, paths.PATH_HEADING_ERROR, paths.PATH_PROGRESS) == \
    (tracking.QTY_CROSS_TRACK_ERROR, tracking.QTY_HEADING_ERROR, tracking.QTY_PROGRESS), \
    "path_errors writes the quantities row directly"


@kernel()
def path_reference_errors(s, p, settings, geometry, memory, quantities):
    """Errors against the packed path ``geometry``, searched near the last match (O(1)).
    The first call after a reset starts at the path's first segment when the robot was
    placed relative to it (MEM_REFERENCE_INDEX 0; a global search could match another
    branch of a self-crossing path there), or searches the whole path for a pose given
    by the reset option (MEM_REFERENCE_INDEX -1)."""
    start = int(memory[MEM_REFERENCE_INDEX])
    if memory[MEM_REFERENCE_STARTED] == 0.0 and start < 0:
        start = global_nearest_index(geometry, s[S_X], s[S_Y])
    index = path_errors(geometry, s[S_X], s[S_Y], s[S_THETA], start, quantities)
    along = quantities[QTY_PROGRESS]
    if memory[MEM_REFERENCE_STARTED] == 0.0:
        memory[MEM_PROGRESS_ORIGIN] = along
        memory[MEM_REFERENCE_STARTED] = 1.0
    memory[MEM_REFERENCE_INDEX] = index
    quantities[QTY_PROGRESS] = along - memory[MEM_PROGRESS_ORIGIN]
    quantities[QTY_CURVATURE] = curvature_at(geometry, along)
    quantities[QTY_CURVATURE_AHEAD_1] = curvature_at(geometry, along + PREVIEW_DISTANCE_0)
    quantities[QTY_CURVATURE_AHEAD_2] = curvature_at(geometry, along + PREVIEW_DISTANCE_1)
    quantities[QTY_CURVATURE_AHEAD_4] = curvature_at(geometry, along + PREVIEW_DISTANCE_2)


QTY_PROGRESS = tracking.QTY_PROGRESS
PREVIEW_DISTANCE_0, PREVIEW_DISTANCE_1, PREVIEW_DISTANCE_2 = PREVIEW_DISTANCES
CURVATURE_OBSERVATIONS: tuple[tuple[str, int, float], ...] = (
    ("curvature", QTY_CURVATURE, 0.0),
    ("curvature_ahead_1", QTY_CURVATURE_AHEAD_1, PREVIEW_DISTANCE_0),
    ("curvature_ahead_2", QTY_CURVATURE_AHEAD_2, PREVIEW_DISTANCE_1),
    ("curvature_ahead_4", QTY_CURVATURE_AHEAD_4, PREVIEW_DISTANCE_2),
)
"""(observation name, quantities slot, m ahead of the robot's foot point) of the
curvature observations: the terms below and the agents' decoding read this one table."""


@kernel()
def curvature_reading(s, p, settings, quantities, memory, action, slot, scale):
    """The path's curvature in quantities slot ``slot`` (QTY_CURVATURE: at the robot,
    QTY_CURVATURE_AHEAD_<d>: d m ahead) / scale (1/m / 1/m), left turn > 0."""
    return quantities[int(slot)] / scale


CURVATURE_TERMS = tuple(
    ObservationTerm(name, curvature_reading, {"slot": slot, "scale": TaskValue("max_curvature")},
                    "k / {max_curvature:g} 1/m, "
                    + (f"{ahead:g} m ahead" if ahead else "at the robot"), scaled)
    for name, slot, ahead in CURVATURE_OBSERVATIONS)
"""The curvature observations, scaled by the task's ``max_curvature``."""


@task_dataclass
class PathTask(TrackingTask):
    """Follow a smooth curved path at ``v_ref``; see
    :class:`~diffdrive_gym.tasks.tracking.task.TrackingTask` for the rest.

    Reset option ``"path"``: (n, 2) waypoints (n >= 2, finite, consecutive points
    distinct). The robot follows the C2 cubic spline through them (chord-length
    parametrised; a closed loop if the last point equals the first), resampled every
    0.1 m and extended straight along its end tangent to ``path_length`` if shorter
    (:func:`diffdrive_gym.tasks.path.geometry.path_from_waypoints`). The robot starts at the
    first waypoint, offset and turned as ``start_offset`` / ``start_heading`` draw (or at
    ``initial_pose``). ``diffdrive_gym.tasks.path.geometry`` has circle, figure-eight and
    sine-lane waypoints.
    """

    max_curvature: float = setting(
        0.3, "bound of the random paths' curvature (0.3: radius >= 3.3 m; at v_ref = 2 m/s "
        "the outer wheel then needs about 16 V of 24); the curvature observations' scale",
        POSITIVE, unit="1/m", episode=True)
    path_length: float = setting(
        80.0, "length of each episode's random path (more than a robot at full voltage "
        "drives in 20 s); an open path continues straight past its end (<= max_path_length)",
        POSITIVE, unit="m", episode=True)
    max_path_length: float = setting(
        120.0, "the longest path a reset option may give (sets the memory per robot: 32 "
        "bytes per 0.1 m)", POSITIVE, unit="m")

    QUANTITIES: ClassVar = QUANTITIES
    MEMORY: ClassVar = MEMORY
    OBSERVATION_TERMS: ClassVar = (*TrackingTask.OBSERVATION_TERMS, *CURVATURE_TERMS)
    RESET_OPTIONS: ClassVar[tuple[str, ...]] = (*TrackingTask.RESET_OPTIONS, "path")
    CURVATURE_PREVIEW: ClassVar = tuple((name, ahead)
                                        for name, _, ahead in CURVATURE_OBSERVATIONS)

    def check_consistency(self) -> None:
        super().check_consistency()
        if self.path_length > self.max_path_length:
            raise ValueError(f"path_length must be <= max_path_length={self.max_path_length}, "
                             f"got {self.path_length!r}")

    @property
    def capacity(self) -> int:
        """Samples per robot's path row."""
        return paths.capacity_for(self.max_path_length, PATH_DS)

    @property
    def geometry(self) -> Geometry:
        return Geometry(
            "path", path_reference_errors, paths.PATH_KERNELS,
            {**paths.PATH_CONSTANTS,
             **{f"PREVIEW_DISTANCE_{k}": d for k, d in enumerate(PREVIEW_DISTANCES)}},
            paths.row_length(self.capacity))

    def check_own_options(self, options: Mapping[str, Any]) -> dict[str, Any]:
        if "path" not in options:
            return {}
        waypoints = paths.check_waypoints(options["path"], "options['path']")
        path = paths.path_from_waypoints(waypoints, PATH_DS, min_length=self.path_length)
        if path.n > self.capacity:
            raise ValueError(f"options['path'] is {path.length:.1f} m long; at most "
                             f"max_path_length={self.max_path_length} m fits")
        return {"path": path}

    def start_episode(self, rng: np.random.Generator, options: Mapping[str, Any],
                      geometry: np.ndarray, memory: np.ndarray) -> np.ndarray:
        pose = super().start_episode(rng, options, geometry, memory)
        # a pose placed relative to the path's start is matched from there; a given one
        # by a search of the whole path
        memory[MEM_REFERENCE_INDEX] = -1.0 if "initial_pose" in options else 0.0
        return pose

    def new_geometry(self, rng: np.random.Generator, options: Mapping[str, Any]) -> np.ndarray:
        path = options.get("path")
        if path is None:
            return paths.random_path_row(rng, self.path_length, self.max_curvature, PATH_DS,
                                         self.capacity)
        return paths.pack(path, self.capacity)

    def start_pose(self, geometry: np.ndarray, offset: float, heading: float) -> np.ndarray:
        x, y, tangent = path_start(geometry)
        return np.array([x - offset * math.sin(tangent), y + offset * math.cos(tangent),
                         tangent + heading])

    def shapes(self, geometry: np.ndarray) -> tuple:
        return (Polyline(path_points(geometry)),)


def path_start(geometry: np.ndarray) -> tuple[float, float, float]:
    """(x, y, tangent heading) of a packed path's first sample."""
    at = paths.PATH_HEADER  # sample 0
    return (float(geometry[at + paths.PATH_X]), float(geometry[at + paths.PATH_Y]),
            float(geometry[at + paths.PATH_HEADING]))


def path_points(geometry: np.ndarray) -> np.ndarray:
    """The samples (n, 2) m of a packed path (for drawing and plots)."""
    return paths.sample_table(geometry)[:, [paths.PATH_X, paths.PATH_Y]]
