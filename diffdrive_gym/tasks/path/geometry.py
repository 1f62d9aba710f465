"""Reference paths for the path-following task: construction, packing, per-step queries.

A path is a smooth planar curve sampled at uniform arc-length spacing ``ds`` (m): sample
``i`` lies at arc length ``s_i = i * ds`` and carries its position (x, y) (m), tangent
heading (rad, unwrapped, i.e. continuous along the path, counter-clockwise from +x) and
signed curvature (1/m, > 0 turning left). :class:`SampledPath` holds those arrays;
:func:`pack` flattens one path into a float64 row so that the env keeps one row per robot
in an ``(n_envs, row_length(capacity))`` array, and the kernels below read it through
named offsets (``PATH_*``).

Construction
------------
- :func:`path_from_waypoints`: a C2 cubic spline through (n, 2) waypoints, parametrised
  by cumulative chord length (natural end conditions for an open path, periodic for a
  closed one whose last waypoint equals its first), then resampled to uniform arc length
  (arc length by Gauss-Legendre quadrature, inverted by Newton's method). Two waypoints
  give the straight segment between them; collinear waypoints give that line exactly.
  Curvature comes from the spline's first and second derivatives. A natural spline has
  zero curvature at its ends, so the straight extension that ``min_length`` (or
  :func:`extend_path`) appends along the end tangent keeps the curvature continuous.
- :func:`random_path`: a curvature-continuous curve from an RNG: straights and arcs joined
  by clothoid ramps (piecewise-linear curvature, ``|k| <= max_curvature``), starting at the
  origin heading +x, heading and position by integration (the compiled
  :func:`integrate_curvature`); :func:`random_path_row` packs the same path straight into
  a row, without the SampledPath between (the env's reset).
- :func:`circle_waypoints`, :func:`figure_eight_waypoints`, :func:`sine_lane_waypoints`,
  :func:`s_bend_waypoints`: common shapes as waypoints (curvature of the defaults <= 0.29
  1/m).

Length: the env must ask for ``length >= v_max_speed * episode_time + margin`` (the
longest distance a robot can drive in an episode); open waypoint paths shorter than that
are extended straight with ``min_length``. Closed paths never end (see below).

Packed row (float64, length ``row_length(capacity)``)
-----------------------------------------------------
Header, at the offsets named ``PATH_N`` ... ``PATH_CAPACITY``: number of samples n, ds (m),
closed flag (1.0 / 0.0), length (m; open: (n - 1) ds, closed: n ds, the closing segment
from the last sample back to the first included), lap turn (rad; closed: heading gained
over one lap, 2 pi times the winding number, 0 for open), search window ahead and behind
(segments), capacity. Then ``capacity`` samples of ``PATH_N_BLOCKS`` values each: value
``block`` (``PATH_X``, ``PATH_Y``, ``PATH_HEADING``, ``PATH_CURVATURE``) of sample i is at
``PATH_HEADER + PATH_N_BLOCKS * i + block``; samples beyond n are zero and never read. A
sample's values lie together, so a step reads a few adjacent cache lines of each robot's
row, not four blocks ``capacity`` values apart (four memory pages per robot and step,
which made a large batch's path step slower per robot than a small one's; see the
speed guide).

Per-step query (kernels)
------------------------
The env keeps, per robot, the last matched *segment index* ``j`` (an int; segment j joins
samples j and j + 1; start an episode at 0, or at :func:`global_nearest_index` for an
arbitrary pose). :func:`path_errors` searches segments ``j - behind ... j + ahead``
(``pack``'s ``window_behind`` = 0.1 m and ``window_ahead`` = 0.5 m by default, rounded up
to whole segments), O(1) per step, for the one nearest to the robot, then projects onto
the circular arc that joins its two samples with their headings: exact for circles and
lines, within O(ds^3 dk/ds) elsewhere (about 1e-6 m / 1e-5 rad at ds = 0.05 m on the
random paths' clothoid ramps, 1e-4 at ds = 0.1 m), and continuous across segments.
Because the window is bounded in arc length, the match never jumps to a far part of a
self-intersecting path (the figure-eight's crossing); because ``window_ahead`` exceeds
the distance a robot travels in one control step, it cannot fall behind (the match
advances at most ``window_ahead`` per call). It could only skip a turn that comes back
within ``window_ahead`` of arc length to the robot, i.e. a hairpin of radius below about
``window_ahead / pi`` (0.16 m by default).
So ``window_ahead`` must be >= max speed * control_dt + margin (0.5 m covers 4 m/s at
0.05 s with 0.3 m to spare).

For a closed path the segment index is unwrapped: it keeps counting past n - 1 (lap k,
segment i is j = k n + i) so that progress grows continuously over laps. For an open path
the first and last segments extend straight along the end tangents: before the start,
progress is negative; beyond the end it exceeds ``length``.

Kernels use only ``math``, other kernels and the integer constants in
:data:`PATH_CONSTANTS` (the code generator must emit those at module level).
"""

from __future__ import annotations

import dataclasses
import functools
import math
from types import ModuleType

import numpy as np

from diffdrive_gym.engine import draws
from diffdrive_gym.simulation.codegen import kernel, load_kernels
from diffdrive_gym.simulation.layout import HUB_FORCE_LAWS
from diffdrive_gym.validation import is_real, positive_number

# Header of the packed row.
PATH_N = 0  # number of samples n
PATH_DS = 1  # m, arc-length spacing of the samples
PATH_CLOSED = 2  # 1.0 if the last sample joins the first, else 0.0
PATH_LENGTH = 3  # m, total arc length (closed: including the closing segment)
PATH_TURN = 4  # rad, heading gained over one lap of a closed path (0 for open)
PATH_AHEAD = 5  # segments searched ahead of the last match
PATH_BEHIND = 6  # segments searched behind the last match
PATH_CAPACITY = 7  # samples the row has room for
PATH_HEADER = 8  # header length; the samples start here
# The values of sample i, at PATH_HEADER + PATH_N_BLOCKS * i + value.
PATH_X = 0  # m
PATH_Y = 1  # m
PATH_HEADING = 2  # rad, unwrapped tangent angle
PATH_CURVATURE = 3  # 1/m, signed (left > 0)
PATH_N_BLOCKS = 4
# Entries of the ``out`` array that path_errors fills (same order as the line task's
# errors: cross-track, heading).
PATH_CROSS_TRACK = 0  # m, signed, left of the path > 0
PATH_HEADING_ERROR = 1  # rad, robot heading - path tangent, wrapped to [-pi, pi)
PATH_PROGRESS = 2  # m, arc length of the projection (unwrapped over laps)
N_PATH_ERRORS = 3

PATH_CONSTANTS: dict[str, int] = {
    "PATH_N": PATH_N, "PATH_DS": PATH_DS, "PATH_CLOSED": PATH_CLOSED,
    "PATH_LENGTH": PATH_LENGTH, "PATH_TURN": PATH_TURN, "PATH_AHEAD": PATH_AHEAD,
    "PATH_BEHIND": PATH_BEHIND, "PATH_CAPACITY": PATH_CAPACITY, "PATH_HEADER": PATH_HEADER,
    "PATH_X": PATH_X, "PATH_Y": PATH_Y, "PATH_HEADING": PATH_HEADING,
    "PATH_CURVATURE": PATH_CURVATURE, "PATH_N_BLOCKS": PATH_N_BLOCKS,
    "PATH_CROSS_TRACK": PATH_CROSS_TRACK, "PATH_HEADING_ERROR": PATH_HEADING_ERROR,
    "PATH_PROGRESS": PATH_PROGRESS, "N_PATH_ERRORS": N_PATH_ERRORS,
}
"""Every layout constant the kernels use, by name: the code generator emits these."""

DEFAULT_DS = 0.05  # m
DEFAULT_WINDOW_AHEAD = 0.5  # m
DEFAULT_WINDOW_BEHIND = 0.1  # m
_GAUSS_NODES, _GAUSS_WEIGHTS = np.polynomial.legendre.leggauss(6)
_SUBDIVISIONS = 8  # quadrature intervals per spline piece


@dataclasses.dataclass(frozen=True, eq=False)
class SampledPath:
    """A path sampled at uniform arc length; the arrays have shape (n,) and are read-only.

    Attributes:
        x, y: m, sample positions.
        heading: rad, tangent angle, unwrapped (continuous along the path).
        curvature: 1/m, signed, > 0 turning left (counter-clockwise).
        s: m, arc length of each sample, ``i * ds``.
        ds: m, the actual spacing (<= the requested one).
        length: m, total arc length (closed: including the segment from the last sample
            back to the first).
        closed: the curve is a loop; its samples cover one lap, the first is not repeated.
    """

    x: np.ndarray
    y: np.ndarray
    heading: np.ndarray
    curvature: np.ndarray
    s: np.ndarray
    ds: float
    length: float
    closed: bool = False

    def __post_init__(self) -> None:
        arrays = {}
        for name in ("x", "y", "heading", "curvature", "s"):
            value = np.array(getattr(self, name), dtype=np.float64)
            if value.ndim != 1 or not np.all(np.isfinite(value)):
                raise ValueError(f"SampledPath.{name} must be a finite 1-D array")
            value.flags.writeable = False
            arrays[name] = value
            object.__setattr__(self, name, value)
        n = len(arrays["x"])
        if any(len(a) != n for a in arrays.values()):
            raise ValueError("SampledPath arrays x, y, heading, curvature, s must have one length")
        if n < (3 if self.closed else 2):
            raise ValueError(f"a {'closed' if self.closed else 'open'} SampledPath needs at least "
                             f"{3 if self.closed else 2} samples, got {n}")
        object.__setattr__(self, "ds", positive_number("SampledPath.ds", self.ds))
        object.__setattr__(self, "length", positive_number("SampledPath.length", self.length))
        object.__setattr__(self, "closed", bool(self.closed))
        # The kernels take sample i to lie at s = i * ds, and the length to match.
        uniform = np.arange(n) * self.ds
        if not np.allclose(arrays["s"], uniform, rtol=0.0, atol=1e-9 * (1.0 + uniform[-1])):
            raise ValueError("SampledPath.s must be i * ds for sample i (uniform arc length)")
        expected = (n if self.closed else n - 1) * self.ds
        if abs(self.length - expected) > 1e-9 * (1.0 + expected):
            raise ValueError(f"SampledPath.length must be {'n' if self.closed else '(n - 1)'} * ds "
                             f"= {expected!r}, got {self.length!r}")

    @classmethod
    def built(cls, x: np.ndarray, y: np.ndarray, heading: np.ndarray, curvature: np.ndarray,
              s: np.ndarray, ds: float, length: float, closed: bool = False) -> SampledPath:
        """A SampledPath from arrays this module computed itself (float64, finite, consistent by
        construction), without the checks of ``__init__`` (a random path per episode)."""
        path = object.__new__(cls)
        for name, value in (("x", x), ("y", y), ("heading", heading),
                            ("curvature", curvature), ("s", s)):
            value.flags.writeable = False
            object.__setattr__(path, name, value)
        for name, value in (("ds", float(ds)), ("length", float(length)),
                            ("closed", bool(closed))):
            object.__setattr__(path, name, value)
        return path

    @property
    def n(self) -> int:
        """Number of samples."""
        return len(self.x)

    @property
    def start_pose(self) -> tuple[float, float, float]:
        """(x m, y m, heading rad) of the path's first sample."""
        return float(self.x[0]), float(self.y[0]), float(self.heading[0])

    @property
    def max_abs_curvature(self) -> float:
        """1/m, the largest |curvature| of the samples."""
        return float(np.max(np.abs(self.curvature)))


# --------------------------------------------------------------------------- validation


def _check_ds(ds: float) -> float:
    return positive_number("ds", ds)


def check_waypoints(waypoints: object, name: str = "waypoints") -> np.ndarray:
    """``waypoints`` as a float64 (n, 2) array if it is one with n >= 2, finite values and
    consecutive points distinct; else ValueError naming ``name`` and the rule."""
    try:
        points = np.array(waypoints, dtype=np.float64)
    except (TypeError, ValueError) as error:
        raise ValueError(f"{name} must be an (n, 2) array of numbers: {error}") from None
    if points.ndim != 2 or points.shape[1] != 2:
        raise ValueError(f"{name} must be an (n, 2) array of (x, y) points, got shape "
                         f"{points.shape}")
    if len(points) < 2:
        raise ValueError(f"{name} must have at least 2 points, got {len(points)}")
    if not np.all(np.isfinite(points)):
        raise ValueError(f"{name} must be finite (no NaN or inf)")
    steps = np.hypot(*np.diff(points, axis=0).T)
    if np.any(steps == 0.0):
        k = int(np.flatnonzero(steps == 0.0)[0])
        raise ValueError(f"{name}: consecutive points must be distinct, points {k} and "
                         f"{k + 1} are both {tuple(points[k])}")
    return points


# --------------------------------------------------------------------------- construction


class _ArcLength:
    """Arc length s(t) of a spline curve: a table at _SUBDIVISIONS points per piece
    (Gauss-Legendre, 6 nodes per interval) and its inverse by Newton's method."""

    def __init__(self, spline, knots: np.ndarray) -> None:
        self.spline = spline
        self.grid = np.concatenate([
            np.linspace(a, b, _SUBDIVISIONS, endpoint=False)
            for a, b in zip(knots[:-1], knots[1:], strict=True)
        ] + [knots[-1:]])
        pieces = self.integral(self.grid[:-1], self.grid[1:])
        self.table = np.concatenate([[0.0], np.cumsum(pieces)])
        self.total = float(self.table[-1])

    def speed(self, t: np.ndarray) -> np.ndarray:
        return np.hypot(*self.spline(t, 1).T)

    def integral(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        half = 0.5 * (b - a)
        nodes = (0.5 * (b + a))[:, None] + half[:, None] * _GAUSS_NODES[None, :]
        values = self.speed(nodes.ravel()).reshape(nodes.shape)
        return half * (values @ _GAUSS_WEIGHTS)

    def inverse(self, targets: np.ndarray) -> np.ndarray:
        """Parameters t at which the arc length equals ``targets`` (m)."""
        grid, table = self.grid, self.table
        k = np.clip(np.searchsorted(table, targets, side="right") - 1, 0, len(grid) - 2)
        lo, hi = grid[k], grid[k + 1]
        t = lo + (targets - table[k]) / (table[k + 1] - table[k]) * (hi - lo)
        for _ in range(6):  # Newton on s(t) - target; converges to rounding in 3-4 steps
            residual = table[k] + self.integral(lo, t) - targets
            t = np.clip(t - residual / self.speed(t), lo, hi)
        return t


def path_from_waypoints(waypoints: np.ndarray, ds: float = DEFAULT_DS,
                        closed: bool | None = None, min_length: float = 0.0) -> SampledPath:
    """The smooth curve through ``waypoints``, resampled every ``ds`` metres of arc length.

    Args:
        waypoints: (n, 2) m, n >= 2, finite, consecutive points distinct. The robot's
            path starts at waypoints[0].
        ds: m, requested spacing; the actual one, ``SampledPath.ds``, is the largest spacing
            <= ds that divides the length into whole segments.
        closed: None: closed if the last waypoint equals the first (then n >= 4). True:
            close the loop (appending the first point if needed). False: open.
        min_length: m; an open path shorter than this is extended straight along its end
            tangent to at least this length (curvature 0 there, as at a natural spline's
            end).

    A C2 cubic spline x(t), y(t) in the cumulative chord length t, natural (zero second
    derivative) at the ends of an open path, periodic for a closed one; two points give a
    straight segment, collinear points their line, exactly.
    """
    from scipy.interpolate import CubicSpline

    points = check_waypoints(waypoints)
    ds = _check_ds(ds)
    if closed is not None and not isinstance(closed, (bool, np.bool_)):
        raise ValueError(f"closed must be None, True or False, got {closed!r}")
    if not (is_real(min_length) and math.isfinite(min_length) and min_length >= 0.0):
        raise ValueError(f"min_length must be a finite number >= 0, got {min_length!r}")
    extent = float(np.max(np.abs(points - points[0]))) or 1.0
    ends_meet = float(np.hypot(*(points[-1] - points[0]))) <= 1e-12 * extent
    if closed is None:
        closed = ends_meet
    if closed:
        if not ends_meet:
            points = np.vstack([points, points[:1]])
        points[-1] = points[0]
        if len(points) < 4:
            raise ValueError(f"waypoints of a closed path must have at least 3 distinct "
                             f"points, got {len(points) - 1}")
    knots = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(points, axis=0).T))])
    if len(points) == 2:
        spline = CubicSpline(knots, points, bc_type=((2, [0.0, 0.0]), (2, [0.0, 0.0])))
    else:
        spline = CubicSpline(knots, points, bc_type="periodic" if closed else "natural")
    # Arc length of the whole curve, then uniform targets.
    arc = _ArcLength(spline, knots)
    total = arc.total
    n_segments = max(1, math.ceil(total / ds - 1e-9))
    spacing = total / n_segments
    targets = np.arange(n_segments + 1) * spacing
    targets[-1] = total
    t = arc.inverse(targets)
    t[0], t[-1] = knots[0], knots[-1]
    xy = spline(t)
    d1 = spline(t, 1)
    d2 = spline(t, 2)
    heading = np.unwrap(np.arctan2(d1[:, 1], d1[:, 0]))
    curvature = (d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]) / np.hypot(*d1.T) ** 3
    if len(points) == 2:  # exact line, no rounding noise from the spline
        direction = (points[1] - points[0]) / total
        xy = points[0] + targets[:, None] * direction
        heading[:] = math.atan2(direction[1], direction[0])
        curvature[:] = 0.0
    if closed:
        path = SampledPath(xy[:-1, 0], xy[:-1, 1], heading[:-1], curvature[:-1],
                    targets[:-1], spacing, total, closed=True)
    else:
        path = SampledPath(xy[:, 0], xy[:, 1], heading, curvature, targets, spacing, total)
    return extend_path(path, min_length) if not closed else path


def extend_path(path: SampledPath, min_length: float) -> SampledPath:
    """``path`` itself if closed or at least ``min_length`` (m) long, else the path with
    samples appended straight along its last tangent (curvature 0, same ds) up to a length
    >= min_length."""
    if path.closed or path.length >= min_length:
        return path
    extra = math.ceil((min_length - path.length) / path.ds - 1e-9)
    steps = np.arange(1, extra + 1) * path.ds
    h = float(path.heading[-1])
    return SampledPath(
        np.concatenate([path.x, path.x[-1] + steps * math.cos(h)]),
        np.concatenate([path.y, path.y[-1] + steps * math.sin(h)]),
        np.concatenate([path.heading, np.full(extra, h)]),
        np.concatenate([path.curvature, np.zeros(extra)]),
        np.concatenate([path.s, path.s[-1] + steps]),
        path.ds, path.length + extra * path.ds,
    )


RANDOM_MAX_SHARPNESS = 0.1  # 1/m^2, the clothoid ramps' rate of curvature change
RANDOM_STRAIGHT_LENGTH = (0.0, 6.0)  # m, the straights' length range
RANDOM_ARC_LENGTH = (1.0, 8.0)  # m, the arcs' length range
RANDOM_MIN_CURVATURE_FRACTION = 0.3  # the gentlest arc's |k| / max_curvature


def random_path(rng: np.random.Generator, length: float, max_curvature: float = 0.3,
                ds: float = DEFAULT_DS, max_sharpness: float = RANDOM_MAX_SHARPNESS,
                straight_length: tuple[float, float] = RANDOM_STRAIGHT_LENGTH,
                arc_length: tuple[float, float] = RANDOM_ARC_LENGTH,
                min_curvature_fraction: float = RANDOM_MIN_CURVATURE_FRACTION) -> SampledPath:
    """A random curvature-continuous path from ``rng``, starting at the origin heading +x.

    The curvature profile k(s) is piecewise linear: a straight of length
    U(straight_length) m, a clothoid ramp to k = +-U(min_curvature_fraction, 1) *
    max_curvature (sign random) at rate max_sharpness (1/m^2), an arc of length
    U(arc_length) m, a ramp back to 0, and again, until ``length`` (m) is reached; the
    samples are exactly ``ds`` (m) apart and the path is at least ``length`` long.
    Heading = integral of k (exact), position = the arc chords between samples.
    """
    if not isinstance(rng, np.random.Generator):
        raise ValueError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
    length = positive_number("length", length)
    max_curvature = positive_number("max_curvature", max_curvature)
    ds = _check_ds(ds)
    max_sharpness = positive_number("max_sharpness", max_sharpness)
    for name, (lo, hi) in (("straight_length", straight_length), ("arc_length", arc_length)):
        if not (math.isfinite(lo) and math.isfinite(hi) and 0.0 <= lo <= hi and hi > 0.0):
            raise ValueError(f"{name} must be (lo, hi) with 0 <= lo <= hi, hi > 0, got "
                             f"{(lo, hi)!r}")
    if not (is_real(min_curvature_fraction) and 0.0 <= min_curvature_fraction <= 1.0):
        raise ValueError(f"min_curvature_fraction must be in [0, 1], got "
                         f"{min_curvature_fraction!r}")
    knots_s, knots_k = _random_knots(rng, length, max_curvature, max_sharpness,
                                     straight_length, arc_length, min_curvature_fraction)
    n_segments = math.ceil(length / ds - 1e-9)
    x, y, heading, curvature = _integrate_curvature(knots_s, knots_k, 0.0, n_segments, ds)
    s = np.arange(n_segments + 1) * ds
    return SampledPath.built(x, y, heading, curvature, s, ds, n_segments * ds)


def random_path_row(rng: np.random.Generator, length: float, max_curvature: float,
                    ds: float, capacity: int) -> np.ndarray:
    """``pack(random_path(rng, length, max_curvature, ds), capacity)``, bit for bit, with
    the defaults' shape ranges and without the SampledPath between: one env reset. The
    arguments are the task's settings, checked when it was made."""
    knots_s, knots_k = _random_knots(rng, length, max_curvature, RANDOM_MAX_SHARPNESS,
                                     RANDOM_STRAIGHT_LENGTH, RANDOM_ARC_LENGTH,
                                     RANDOM_MIN_CURVATURE_FRACTION)
    n = math.ceil(length / ds - 1e-9) + 1
    if n > capacity:
        raise ValueError(f"capacity must be >= the path's {n} samples, got {capacity}")
    row = np.zeros(row_length(capacity))
    _write_header(row, n, ds, False, (n - 1) * ds, 0.0, DEFAULT_WINDOW_AHEAD,
                  DEFAULT_WINDOW_BEHIND, capacity)
    _construction_kernels().integrate_curvature(
        np.array(knots_s), np.array(knots_k), 0.0, float(ds), sample_table(row).T)
    return row


def _random_knots(rng: np.random.Generator, length: float, max_curvature: float,
                  max_sharpness: float, straight_length: tuple[float, float],
                  arc_length: tuple[float, float], min_curvature_fraction: float
                  ) -> tuple[list[float], list[float]]:
    """The knots (s m, k 1/m) of :func:`random_path`'s piecewise-linear curvature."""
    knots_s, knots_k = [0.0], [0.0]
    while knots_s[-1] < length:
        s = knots_s[-1] + draws.uniform(rng, *straight_length)
        sign = (-1.0, 1.0)[rng.integers(0, 2)]  # rng.choice((-1.0, 1.0)), 4x faster
        k = sign * draws.uniform(rng, min_curvature_fraction, 1.0) * max_curvature
        ramp = abs(k) / max_sharpness
        arc = draws.uniform(rng, *arc_length)
        knots_s += [s, s + ramp, s + ramp + arc, s + 2.0 * ramp + arc]
        knots_k += [0.0, k, k, 0.0]
    return knots_s, knots_k


def _integrate_curvature(knots_s, knots_k, heading0: float, n_segments: int, ds: float):
    """Samples (x, y, heading, curvature), each (n_segments + 1,), of the curve from the
    origin with initial heading ``heading0`` (rad) whose curvature is the piecewise-linear
    interpolant of (knots_s m, knots_k 1/m), by the compiled
    :func:`integrate_curvature`."""
    out = np.empty((4, n_segments + 1))
    _construction_kernels().integrate_curvature(
        np.ascontiguousarray(knots_s, dtype=np.float64),
        np.ascontiguousarray(knots_k, dtype=np.float64), float(heading0), float(ds), out)
    return out[0], out[1], out[2], out[3]


@kernel("void(float64[::1], float64[::1], float64, float64, float64[:, :])")
def integrate_curvature(knots_s, knots_k, heading0, ds, out):
    """The curve from the origin with initial heading ``heading0`` (rad) whose curvature
    is the piecewise-linear interpolant of (knots_s m, non-decreasing from 0, knots_k
    1/m; held at its last value beyond the last knot), sampled at s = i ds (m) into
    ``out`` (4, m): rows x, y (m), heading (rad), curvature (1/m) (a view of a packed
    row's samples, or an array of its own).

    The heading is the curvature's exact integral (piecewise quadratic); each step
    between samples is the chord of the circular arc with the step's heading change,
    exact for constant curvature (within O(ds^3 dk/ds) on the clothoid ramps). Heading
    and curvature are numpy's formulas bit for bit (the module's integration before it
    was compiled); x and y take libm's sine and cosine where numpy used its own, so they
    differ from that integration's by a few ulp (7e-15 m over 80 m).
    """
    last = knots_s.shape[0] - 1
    piece = 0  # the knot interval of s: the last knot <= s, at most the last interval
    at_knot = 0.0  # heading gained from s = 0 to knots_s[piece]
    x = 0.0
    y = 0.0
    previous = 0.0
    for i in range(out.shape[1]):
        s = i * ds
        while piece < last - 1 and knots_s[piece + 1] <= s:
            at_knot += 0.5 * (knots_s[piece + 1] - knots_s[piece]) * (
                knots_k[piece + 1] + knots_k[piece])
            piece += 1
        into = s - knots_s[piece]
        width = knots_s[piece + 1] - knots_s[piece]
        slope = (knots_k[piece + 1] - knots_k[piece]) / width if width > 0.0 else 0.0
        heading = heading0 + at_knot + knots_k[piece] * into + 0.5 * slope * (into * into)
        if s >= knots_s[last]:
            curvature = knots_k[last]
        elif into == 0.0:
            curvature = knots_k[piece]
        else:
            curvature = slope * into + knots_k[piece]
        if i > 0:
            turn = heading - previous
            chord = ds
            if turn != 0.0:
                half_turn = math.pi * (turn / (2.0 * math.pi))
                chord = ds * (math.sin(half_turn) / half_turn)
            middle = previous + 0.5 * turn
            x += chord * math.cos(middle)
            y += chord * math.sin(middle)
        out[0, i] = x
        out[1, i] = y
        out[2, i] = heading
        out[3, i] = curvature
        previous = heading


CONSTRUCTION_KERNELS = (integrate_curvature,)
"""The kernels that build paths (``_construction_kernels()`` compiles them)."""


@functools.cache
def _construction_kernels() -> ModuleType:
    """The path-construction kernels, compiled once and cached on disk like the step's
    (:func:`diffdrive_gym.simulation.codegen.load_kernels`; they use no model, so the
    hub-force law is any)."""
    return load_kernels(HUB_FORCE_LAWS[0], CONSTRUCTION_KERNELS)


def circle_waypoints(radius: float = 5.0, n: int = 64, turns: float = 1.0) -> np.ndarray:
    """Waypoints (m, shape (round(n * turns) + 1, 2)) on a counter-clockwise circle of
    ``radius`` (m) centred at (0, radius): it starts at the origin heading +x, with ``n``
    points per turn. For a whole number of turns the last point equals the first (a
    closed path for :func:`path_from_waypoints`). Curvature 1 / radius."""
    radius = positive_number("radius", radius)
    turns = positive_number("turns", turns)
    if not (isinstance(n, (int, np.integer)) and n >= 4):
        raise ValueError(f"n must be an integer >= 4 (points per turn), got {n!r}")
    count = max(2, round(n * turns))
    angle = np.linspace(0.0, 2.0 * math.pi * turns, count + 1)
    points = np.column_stack([radius * np.sin(angle), radius * (1.0 - np.cos(angle))])
    if float(turns).is_integer():
        points[-1] = points[0]
    return points


def figure_eight_waypoints(lobe_radius: float = 3.5, ramp_length: float = 2.0,
                           crossing_angle: float = math.pi / 4,
                           spacing: float = 0.25) -> np.ndarray:
    """Waypoints (m, shape (m + 1, 2), last = first) of a closed, curvature-continuous
    figure-eight, about ``spacing`` (m) apart.

    It starts at its crossing, the origin, heading ``crossing_angle`` (rad, up and to the
    right), runs the right lobe clockwise and the left one (its mirror image)
    counter-clockwise. Each lobe: a straight from the crossing, a clothoid ramp of
    ``ramp_length`` (m) to curvature 1 / lobe_radius, an arc, the mirrored ramp and
    straight back to the crossing; the straight's length makes the loop close. Largest
    curvature 1 / lobe_radius (0.286 1/m by default; lobes span about 4.3 lobe_radius
    across, the whole figure 8.6 lobe_radius wide).
    """
    from scipy.optimize import brentq

    radius = positive_number("lobe_radius", lobe_radius)
    ramp = positive_number("ramp_length", ramp_length)
    alpha = positive_number("crossing_angle", crossing_angle)
    spacing = positive_number("spacing", spacing)
    if alpha >= math.pi / 2:
        raise ValueError(f"crossing_angle must be in (0, pi/2), got {crossing_angle!r}")
    k0 = 1.0 / radius
    turn = math.pi + 2.0 * alpha  # heading change per lobe
    arc = turn / k0 - ramp
    if arc < 0.0:
        raise ValueError(f"ramp_length must be <= (pi + 2 crossing_angle) lobe_radius = "
                         f"{turn / k0:.6g} m, got {ramp_length!r}")
    ds = 0.005

    def lobe(straight: float, sign: float):
        knots_s = np.cumsum([0.0, straight, ramp, arc, ramp, straight])
        knots_k = sign * k0 * np.array([0.0, 0.0, 1.0, 1.0, 0.0, 0.0])
        return knots_s, knots_k

    def tip_height(straight: float) -> float:
        knots_s, knots_k = lobe(straight, -1.0)
        half = 0.5 * knots_s[-1]
        n_segments = math.ceil(half / ds)
        _, y, _, _ = _integrate_curvature(knots_s, knots_k, alpha, n_segments, half / n_segments)
        return float(y[-1])

    straight = brentq(tip_height, 0.0, 10.0 * radius, xtol=1e-12)
    s1, k1 = lobe(straight, -1.0)
    s2, k2 = lobe(straight, 1.0)
    knots_s = np.concatenate([s1, s1[-1] + s2[1:]])
    knots_k = np.concatenate([k1, k2[1:]])
    total = float(knots_s[-1])
    count = max(8, round(total / spacing))
    n_segments = count * math.ceil(total / count / ds)
    x, y, _, _ = _integrate_curvature(knots_s, knots_k, alpha, n_segments, total / n_segments)
    step = n_segments // count
    points = np.column_stack([x[::step], y[::step]])
    points[-1] = points[0]
    return points


def s_bend_waypoints(radius: float = 6.0, turn: float = math.pi / 2, lead: float = 4.0,
                     ramp_length: float = 2.0, tail: float = 30.0,
                     spacing: float = 0.25) -> np.ndarray:
    """Waypoints (m, shape (m + 1, 2)), about ``spacing`` (m) apart, of a curvature-
    continuous S-bend: from the origin heading +x, a straight of ``lead`` m, a left bend
    of ``turn`` rad at radius ``radius`` (m), the mirrored right bend back to heading +x
    and a straight of ``tail`` m. Clothoid ramps of ``ramp_length`` m lead into each
    bend and out of it (from +1 / radius to -1 / radius, twice as long, between them);
    largest curvature 1 / radius (0.167 1/m by default). The default is 57 m long and
    14 m wide; a 20 s episode at 2 m/s ends on the tail straight."""
    radius = positive_number("radius", radius)
    turn = positive_number("turn", turn)
    lead = positive_number("lead", lead)
    ramp = positive_number("ramp_length", ramp_length)
    tail = positive_number("tail", tail)
    spacing = positive_number("spacing", spacing)
    k0 = 1.0 / radius
    arc = turn / k0 - ramp  # the ramps turn the rest: ramp * k0 / 2 each side of the arc
    if arc < 0.0:
        raise ValueError(f"ramp_length must be <= turn * radius = {turn / k0:.6g} m, got "
                         f"{ramp_length!r}")
    knots_s = np.cumsum([0.0, lead, ramp, arc, 2.0 * ramp, arc, ramp, tail])
    knots_k = k0 * np.array([0.0, 0.0, 1.0, 1.0, -1.0, -1.0, 0.0, 0.0])
    total = float(knots_s[-1])
    count = max(2, round(total / spacing))
    ds = 0.005
    n_segments = count * math.ceil(total / count / ds)
    x, y, _, _ = _integrate_curvature(knots_s, knots_k, 0.0, n_segments, total / n_segments)
    step = n_segments // count
    return np.column_stack([x[::step], y[::step]])


def sine_lane_waypoints(amplitude: float = 1.0, wavelength: float = 20.0,
                        length: float = 100.0, points_per_wavelength: int = 32) -> np.ndarray:
    """Waypoints (m, shape (m, 2)) of the lane y = amplitude sin(2 pi x / wavelength),
    x in [0, length]: it starts at the origin heading atan(2 pi amplitude / wavelength);
    largest curvature amplitude (2 pi / wavelength)^2 (0.099 1/m by default)."""
    amplitude = positive_number("amplitude", amplitude)
    wavelength = positive_number("wavelength", wavelength)
    length = positive_number("length", length)
    if not (isinstance(points_per_wavelength, (int, np.integer)) and points_per_wavelength >= 4):
        raise ValueError(f"points_per_wavelength must be an integer >= 4, got "
                         f"{points_per_wavelength!r}")
    count = max(2, math.ceil(points_per_wavelength * length / wavelength))
    x = np.linspace(0.0, length, count + 1)
    return np.column_stack([x, amplitude * np.sin(2.0 * math.pi * x / wavelength)])


# --------------------------------------------------------------------------- packing


def row_length(capacity: int) -> int:
    """Length of a packed row with room for ``capacity`` samples."""
    if not (isinstance(capacity, (int, np.integer)) and capacity >= 2):
        raise ValueError(f"capacity must be an integer >= 2, got {capacity!r}")
    return PATH_HEADER + PATH_N_BLOCKS * int(capacity)


def capacity_for(length: float, ds: float = DEFAULT_DS) -> int:
    """Samples a path of ``length`` (m) at spacing ``ds`` (m) needs (with one spare)."""
    length = positive_number("length", length)
    return math.ceil(length / _check_ds(ds)) + 2


def pack(path: SampledPath, capacity: int | None = None,
         window_ahead: float = DEFAULT_WINDOW_AHEAD,
         window_behind: float = DEFAULT_WINDOW_BEHIND) -> np.ndarray:
    """``path`` as one float64 row of length ``row_length(capacity)`` (capacity defaults to
    path.n). ``window_ahead`` / ``window_behind`` (m, rounded up to whole segments) bound
    the nearest-point search around the last match; see the module docstring."""
    if not isinstance(path, SampledPath):
        raise ValueError(f"path must be a SampledPath, got {type(path).__name__}")
    capacity = path.n if capacity is None else capacity
    size = row_length(capacity)
    if path.n > capacity:
        raise ValueError(f"capacity must be >= the path's {path.n} samples, got {capacity}")
    window_ahead = positive_number("window_ahead", window_ahead)
    if not (is_real(window_behind) and math.isfinite(window_behind) and window_behind >= 0):
        raise ValueError(f"window_behind must be a finite number >= 0, got {window_behind!r}")
    turn = 0.0
    if path.closed:
        # Heading gained over one lap: the closing segment's turn is taken from the
        # curvature, then the total rounded to a multiple of 2 pi (exact for a loop).
        closing = path.heading[-1] - path.heading[0] + 0.5 * path.ds * (
            path.curvature[-1] + path.curvature[0])
        turn = 2.0 * math.pi * round(closing / (2.0 * math.pi))
    row = np.zeros(size)
    _write_header(row, path.n, path.ds, path.closed, path.length, turn, window_ahead,
                  window_behind, capacity)
    samples = sample_table(row)
    for block, values in ((PATH_X, path.x), (PATH_Y, path.y), (PATH_HEADING, path.heading),
                          (PATH_CURVATURE, path.curvature)):
        samples[:, block] = values
    return row


def sample_table(row: np.ndarray) -> np.ndarray:
    """The n samples of a packed row as a view of shape (n, PATH_N_BLOCKS): columns
    PATH_X, PATH_Y (m), PATH_HEADING (rad), PATH_CURVATURE (1/m)."""
    n, capacity = int(row[PATH_N]), int(row[PATH_CAPACITY])
    end = PATH_HEADER + PATH_N_BLOCKS * capacity
    return row[PATH_HEADER:end].reshape(capacity, PATH_N_BLOCKS)[:n]


def _write_header(row: np.ndarray, n: int, ds: float, closed: bool, length: float,
                  turn: float, window_ahead: float, window_behind: float,
                  capacity: int) -> None:
    """The header of a packed row (see the module docstring)."""
    row[PATH_N] = n
    row[PATH_DS] = ds
    row[PATH_CLOSED] = 1.0 if closed else 0.0
    row[PATH_LENGTH] = length
    row[PATH_TURN] = turn
    row[PATH_AHEAD] = math.ceil(window_ahead / ds - 1e-9)
    row[PATH_BEHIND] = math.ceil(window_behind / ds - 1e-9)
    row[PATH_CAPACITY] = capacity


# --------------------------------------------------------------------------- kernels


@kernel()
def path_segment_count(row):
    """Number of segments: n - 1 for an open path, n for a closed one."""
    n = int(row[PATH_N])
    if row[PATH_CLOSED] != 0.0:
        return n
    return n - 1


@kernel()
def nearest_segment_in(row, first, last, x, y):
    """The segment (unwrapped index) among first ... last whose chord is nearest to
    (x, y) m; ties go to the earlier one. The chords' length is taken as ds (true to
    O((k ds)^2) relative, enough to choose a segment; path_errors then projects exactly).
    One pass, no division, no allocation."""
    n = int(row[PATH_N])
    bx = PATH_HEADER + PATH_X
    by = PATH_HEADER + PATH_Y
    inverse_ds2 = 1.0 / (row[PATH_DS] * row[PATH_DS])
    i0 = first % n
    if i0 < 0:
        i0 += n
    ax = row[bx + PATH_N_BLOCKS * i0]
    ay = row[by + PATH_N_BLOCKS * i0]
    best = first
    best_d2 = math.inf
    for j in range(first, last + 1):
        i1 = i0 + 1
        if i1 == n:
            i1 = 0
        bx1 = row[bx + PATH_N_BLOCKS * i1]
        by1 = row[by + PATH_N_BLOCKS * i1]
        dx = bx1 - ax
        dy = by1 - ay
        u = ((x - ax) * dx + (y - ay) * dy) * inverse_ds2
        u = min(max(u, 0.0), 1.0)
        ex = x - ax - u * dx
        ey = y - ay - u * dy
        d2 = ex * ex + ey * ey
        if d2 < best_d2:
            best = j
            best_d2 = d2
        ax = bx1
        ay = by1
        i0 = i1
    return best


@kernel()
def nearest_index(row, x, y, start_index):
    """Segment (unwrapped index) nearest to (x, y) m among start_index - behind ...
    start_index + ahead (the row's window, PATH_BEHIND / PATH_AHEAD); an open path clamps
    the window to its segments. O(window), independent of the path's length."""
    n_segments = path_segment_count(row)
    first = start_index - int(row[PATH_BEHIND])
    last = start_index + int(row[PATH_AHEAD])
    if row[PATH_CLOSED] == 0.0:
        first = min(max(first, 0), n_segments - 1)
        last = min(max(last, 0), n_segments - 1)
    return nearest_segment_in(row, first, last, x, y)


@kernel()
def global_nearest_index(row, x, y):
    """Segment nearest to (x, y) m over the whole path, O(n): for a start anywhere."""
    return nearest_segment_in(row, 0, path_segment_count(row) - 1, x, y)


@kernel()
def path_errors(row, x, y, theta, start_index, out):
    """Errors of the pose (x m, y m, theta rad) against the path, searched from segment
    start_index; returns the matched segment (store it for the next step).

    Writes out[PATH_CROSS_TRACK] (m, left > 0), out[PATH_HEADING_ERROR] (rad, theta -
    tangent, wrapped to [-pi, pi)) and out[PATH_PROGRESS] (m, arc length of the foot
    point). The foot is on the circular arc through the segment's samples with their
    headings; before the first / beyond the last sample of an open path, on the straight
    line along the end tangent.
    """
    j = nearest_index(row, x, y, start_index)
    n = int(row[PATH_N])
    ds = row[PATH_DS]
    closed = row[PATH_CLOSED] != 0.0
    i0 = j % n
    if i0 < 0:
        i0 += n
    i1 = i0 + 1
    bx = PATH_HEADER + PATH_X
    by = PATH_HEADER + PATH_Y
    bh = PATH_HEADER + PATH_HEADING
    h0 = row[bh + PATH_N_BLOCKS * i0]
    if i1 == n:
        i1 = 0
        h1 = row[bh + PATH_N_BLOCKS * i1] + row[PATH_TURN]
    else:
        h1 = row[bh + PATH_N_BLOCKS * i1]
    c0 = math.cos(h0)
    s0 = math.sin(h0)
    rx = x - row[bx + PATH_N_BLOCKS * i0]
    ry = y - row[by + PATH_N_BLOCKS * i0]
    a = c0 * rx + s0 * ry  # along the tangent at sample i0
    b = -s0 * rx + c0 * ry  # along the left normal
    k = (h1 - h0) / ds  # curvature of the arc joining the two samples
    if not closed and j == 0 and a < 0.0:
        cross, sigma, tangent = b, a, h0  # before the start: straight back
    else:
        c1 = math.cos(h1)
        s1 = math.sin(h1)
        rx1 = x - row[bx + PATH_N_BLOCKS * i1]
        ry1 = y - row[by + PATH_N_BLOCKS * i1]
        a1 = c1 * rx1 + s1 * ry1
        if not closed and j == n - 2 and a1 > 0.0:  # beyond the end: straight on
            cross = -s1 * rx1 + c1 * ry1
            sigma = ds + a1
            tangent = h1
        elif 1.0 - k * b <= 0.0:  # at or beyond the centre of curvature: chord instead
            cross = b
            sigma = min(max(a, 0.0), ds)
            tangent = h0 + k * sigma
        else:
            q = math.sqrt((k * a) * (k * a) + (1.0 - k * b) * (1.0 - k * b))
            cross = (2.0 * b - k * (a * a + b * b)) / (1.0 + q)
            if abs(k) > 1e-12:
                sigma = math.atan2(k * a, 1.0 - k * b) / k
            else:
                sigma = a
            tangent = h0 + k * sigma
    error = theta - tangent
    out[PATH_CROSS_TRACK] = cross
    # wrapped to [-pi, pi) as diffdrive_gym.engine.geometry.wrap_angle
    out[PATH_HEADING_ERROR] = error - 2.0 * math.pi * math.floor((error + math.pi)
                                                                 / (2.0 * math.pi))
    out[PATH_PROGRESS] = j * ds + sigma
    return j


@kernel()
def curvature_at(row, s):
    """Curvature (1/m) at arc length s (m), linearly interpolated between samples; an open
    path holds its first / last value before / beyond its ends, a closed one repeats."""
    n = int(row[PATH_N])
    ds = row[PATH_DS]
    bk = PATH_HEADER + PATH_CURVATURE
    if row[PATH_CLOSED] != 0.0:
        length = row[PATH_LENGTH]
        s = s - length * math.floor(s / length)
        u = s / ds
        i0 = min(int(math.floor(u)), n - 1)
        i1 = i0 + 1
        if i1 == n:
            i1 = 0
    else:
        if s <= 0.0:
            return row[bk]
        u = s / ds
        if u >= n - 1:
            return row[bk + PATH_N_BLOCKS * (n - 1)]
        i0 = int(math.floor(u))
        i1 = i0 + 1
    f = u - i0
    return (1.0 - f) * row[bk + PATH_N_BLOCKS * i0] + f * row[bk + PATH_N_BLOCKS * i1]


@kernel("void(float64[:, ::1], float64[:, ::1], int64[::1], float64[:, ::1])")
def path_errors_batch(rows, poses, indices, out):
    """path_errors for every robot: rows (n, row_len), poses (n, 3) = (x, y, theta),
    indices (n,) last matches, updated in place, out (n, N_PATH_ERRORS)."""
    for r in range(rows.shape[0]):
        indices[r] = path_errors(rows[r], poses[r, 0], poses[r, 1], poses[r, 2],
                                 indices[r], out[r])


PATH_KERNELS = (path_segment_count, nearest_segment_in, nearest_index,
                global_nearest_index, path_errors, curvature_at, path_errors_batch)
"""The kernels in dependency order, for ``codegen`` (needs the PATH_CONSTANTS emitted)."""
