"""Path geometry: construction, the packed row, and the per-step path-error kernels.

Closed forms for a circle and a line given as waypoints, agreement with the line task's
errors, the local nearest-point search walking along random paths (hypothesis, derandomised),
and the kernels compiled by numba agreeing with the plain-Python ones.
"""

from __future__ import annotations

import importlib.util
import inspect
import math
import re
import sys
import textwrap

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from diffdrive_gym.engine.geometry import wrap_angle
from diffdrive_gym.tasks.line.reference import LINE_HEADING, LINE_X, LINE_Y, line_errors
from diffdrive_gym.tasks.line.task import LineTask
from diffdrive_gym.tasks.path import geometry as P
from diffdrive_gym.tasks.tracking.quantities import QTY_CROSS_TRACK_ERROR, QTY_HEADING_ERROR

DERANDOMIZED = settings(derandomize=True, max_examples=25, deadline=None, database=None)


def errors(row, x, y, theta, start):
    out = np.zeros(P.N_PATH_ERRORS)
    j = P.path_errors(row, x, y, theta, start, out)
    return j, out


@pytest.fixture(scope="module")
def compiled(tmp_path_factory):
    """The path kernels compiled by numba in one generated module, the way codegen does:
    the layout constants at module level, then the kernel sources in order."""
    header = textwrap.dedent('''\
        import math

        import numpy as np
        from numba import njit


        def kernel(signature=None):
            if signature is None:
                return njit(error_model="numpy", inline="always")
            return njit(signature, error_model="numpy")

        ''')
    constants = "".join(f"{name} = {value}\n" for name, value in P.PATH_CONSTANTS.items())
    sources = [textwrap.dedent(inspect.getsource(f)) for f in P.PATH_KERNELS]
    path = tmp_path_factory.mktemp("kernels") / "path_kernels_test.py"
    path.write_text("\n\n".join([header, constants, *sources]))
    spec = importlib.util.spec_from_file_location("path_kernels_test", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules["path_kernels_test"] = module
    spec.loader.exec_module(module)
    return module


# --------------------------------------------------------------------------- closed forms


def test_circle_errors_match_closed_form():
    radius = 5.0
    path = P.path_from_waypoints(P.circle_waypoints(radius, n=64))
    assert path.closed
    assert path.length == pytest.approx(2 * math.pi * radius, abs=1e-4)
    assert np.allclose(path.curvature, 1 / radius, atol=2e-3)
    same = P.path_from_waypoints(P.circle_waypoints(radius, n=64)[:-1], closed=True)
    assert same.closed and np.allclose(same.x, path.x, atol=1e-12)
    row = P.pack(path)
    assert row[P.PATH_TURN] == pytest.approx(2 * math.pi)
    rng = np.random.default_rng(1)
    j = 0
    # Two laps, forward in steps up to 0.2 m, random offsets (left > 0 = towards the centre).
    phi = 0.0
    while phi < 4 * math.pi:
        d = rng.uniform(-1.5, 1.5)
        theta = rng.uniform(-math.pi, math.pi)
        x = (radius - d) * math.sin(phi)
        y = radius - (radius - d) * math.cos(phi)
        j, out = errors(row, x, y, theta, j)
        assert out[P.PATH_CROSS_TRACK] == pytest.approx(d, abs=1e-4)
        assert abs(wrap_angle(out[P.PATH_HEADING_ERROR] - (theta - phi))) < 1e-4
        assert -math.pi <= out[P.PATH_HEADING_ERROR] < math.pi
        assert out[P.PATH_PROGRESS] == pytest.approx(radius * phi, abs=1e-4)
        phi += rng.uniform(0.0, 0.2) / radius


@pytest.mark.parametrize("waypoints", [
    [[0.0, 0.0], [3.0, 4.0]],
    [[-1.0, 2.0], [1.0, 3.0], [5.0, 5.0], [9.0, 7.0]],  # collinear: the spline is the line
    [[2.0, 1.0], [-4.0, 1.0]],
])
def test_straight_line_errors_are_exact(waypoints):
    points = np.array(waypoints)
    path = P.path_from_waypoints(points)
    direction = points[-1] - points[0]
    total = float(np.hypot(*direction))
    h = math.atan2(direction[1], direction[0])
    assert path.length == pytest.approx(total, abs=1e-12)
    assert np.allclose(path.heading, h, atol=1e-12)
    assert np.allclose(path.curvature, 0.0, atol=1e-12)
    row = P.pack(path)
    rng = np.random.default_rng(2)
    j = 0
    for s in np.linspace(-2.0, total + 3.0, 400):  # including straight on before / beyond
        d, theta = rng.uniform(-2, 2), rng.uniform(-4, 4)
        x = points[0, 0] + s * math.cos(h) - d * math.sin(h)
        y = points[0, 1] + s * math.sin(h) + d * math.cos(h)
        j, out = errors(row, x, y, theta, j)
        assert out[P.PATH_CROSS_TRACK] == pytest.approx(d, abs=1e-12)
        assert out[P.PATH_HEADING_ERROR] == pytest.approx(wrap_angle(theta - h), abs=1e-12)
        assert out[P.PATH_PROGRESS] == pytest.approx(s, abs=1e-12)


@pytest.mark.parametrize("line_heading", [0.0, 0.7, -2.5, math.pi])
def test_straight_path_gives_the_line_tasks_errors(line_heading):
    task = LineTask(line_heading=line_heading)
    geometry = task.new_geometry(np.random.default_rng(0), {})
    lx, ly, h = geometry[LINE_X], geometry[LINE_Y], geometry[LINE_HEADING]
    path = P.path_from_waypoints([[lx, ly], [lx + 200 * math.cos(h), ly + 200 * math.sin(h)]])
    row = P.pack(path)
    params = np.ones(11)
    rng = np.random.default_rng(3)
    j = 0
    for s in np.linspace(0.0, 150.0, 300):
        d, theta = rng.uniform(-2, 2), rng.uniform(-10, 10)
        state = np.zeros(9)
        state[:3] = (lx + s * math.cos(h) - d * math.sin(h),
                     ly + s * math.sin(h) + d * math.cos(h), theta)
        line = np.zeros(len(LineTask.QUANTITIES))
        line_errors(state, params, task.settings_array(), geometry,
                    np.zeros(len(LineTask.memory_names())), line)
        j, out = errors(row, state[0], state[1], state[2], j)
        assert out[P.PATH_CROSS_TRACK] == pytest.approx(line[QTY_CROSS_TRACK_ERROR], abs=1e-12)
        assert out[P.PATH_HEADING_ERROR] == pytest.approx(line[QTY_HEADING_ERROR], abs=1e-12)


def test_figure_eight_crossing_keeps_its_branch():
    path = P.path_from_waypoints(P.figure_eight_waypoints())
    assert path.closed and path.max_abs_curvature <= 0.3
    assert path.start_pose[:2] == (0.0, 0.0)
    row = P.pack(path)
    assert row[P.PATH_TURN] == 0.0  # winding number 0
    j = 0
    for i in range(0, 3 * path.n, 3):  # three laps through the crossing, on the path
        k = i % path.n
        x, y = path.x[k], path.y[k]
        j, out = errors(row, x, y, path.heading[k], j)
        # At a sample the foot may be the end of the arc model of the previous segment,
        # which misses the sample by O(ds^3 dk/ds).
        assert out[P.PATH_PROGRESS] == pytest.approx(i * path.ds, abs=1e-5)
        assert abs(out[P.PATH_CROSS_TRACK]) < 1e-5
        assert abs(out[P.PATH_HEADING_ERROR]) < 1e-5


# --------------------------------------------------------------------------- local search


@DERANDOMIZED
@given(seed=st.integers(0, 2**32 - 1), max_curvature=st.floats(0.05, 2.0),
       offset_fraction=st.floats(0.0, 1.0), max_step=st.integers(0, 4))
def test_search_follows_the_walker_through_tight_turns(seed, max_curvature, offset_fraction,
                                                       max_step):
    """A pose walking forward along a random path (steps up to 4 ds = 0.2 m, the most a
    robot moves in one control step; offsets up to half the smallest radius of curvature,
    at most 1.5 m): the match never jumps back nor skips ahead, the progress is the
    walker's arc length, cross-track and heading errors are its offset and heading."""
    rng = np.random.default_rng(seed)
    sharpness = max(0.1, max_curvature)  # 1/m^2
    path = P.random_path(rng, 40.0, max_curvature=max_curvature, max_sharpness=sharpness)
    assert path.max_abs_curvature <= max_curvature * (1 + 1e-12)
    row = P.pack(path)
    # The arc model between samples is exact for arcs and lines and within O(ds^3 dk/ds)
    # on the clothoid ramps.
    tol = 1e-7 + path.ds**3 * sharpness
    max_offset = offset_fraction * min(1.5, 0.5 / max_curvature)
    j = 0
    i = 0
    previous = -math.inf
    while i < path.n:
        d = rng.uniform(-max_offset, max_offset)
        h = path.heading[i]
        x = path.x[i] - d * math.sin(h)
        y = path.y[i] + d * math.cos(h)
        j_new, out = errors(row, x, y, h + 0.3, j)
        assert j_new >= j - row[P.PATH_BEHIND]
        assert out[P.PATH_PROGRESS] == pytest.approx(path.s[i], abs=tol)
        assert out[P.PATH_PROGRESS] >= previous - 1e-9
        assert out[P.PATH_CROSS_TRACK] == pytest.approx(d, abs=tol)
        assert out[P.PATH_HEADING_ERROR] == pytest.approx(0.3, abs=tol)
        previous = out[P.PATH_PROGRESS]
        j = j_new
        i += 1 + int(rng.integers(0, max_step + 1)) if max_step else 1


@DERANDOMIZED
@given(seed=st.integers(0, 2**32 - 1), data=st.data())
def test_errors_between_samples_are_continuous(seed, data):
    """Off-sample poses: progress and cross-track error change continuously (within the
    change of the pose) as the pose moves along the path."""
    path = P.random_path(np.random.default_rng(seed), 20.0)
    row = P.pack(path)
    d = data.draw(st.floats(-1.0, 1.0))
    s_values = np.linspace(0.0, path.length - 0.1, 2000)
    x = np.interp(s_values, path.s, path.x) - d * np.sin(np.interp(s_values, path.s, path.heading))
    y = np.interp(s_values, path.s, path.y) + d * np.cos(np.interp(s_values, path.s, path.heading))
    j = 0
    last = None
    for xi, yi in zip(x, y, strict=True):
        j, out = errors(row, xi, yi, 0.0, j)
        if last is not None:
            moved = math.hypot(xi - last[0], yi - last[1])
            assert abs(out[P.PATH_PROGRESS] - last[2]) <= 1.6 * moved + 1e-9
            assert abs(out[P.PATH_CROSS_TRACK] - last[3]) <= 1.1 * moved + 1e-9
        last = (xi, yi, out[P.PATH_PROGRESS], out[P.PATH_CROSS_TRACK])


def test_window_is_bounded_and_global_search_finds_far_points():
    path = P.path_from_waypoints(P.circle_waypoints(5.0))
    row = P.pack(path, window_ahead=0.5, window_behind=0.1)
    assert row[P.PATH_AHEAD] == math.ceil(0.5 / path.ds - 1e-9)
    assert row[P.PATH_BEHIND] == math.ceil(0.1 / path.ds - 1e-9)
    far = path.n // 2  # the opposite side of the circle
    j = P.nearest_index(row, path.x[far], path.y[far], 0)
    assert -row[P.PATH_BEHIND] <= j <= row[P.PATH_AHEAD]
    assert P.global_nearest_index(row, path.x[far], path.y[far]) in (far - 1, far)


def test_open_path_progress_before_start_and_beyond_end():
    path = P.path_from_waypoints(P.sine_lane_waypoints(length=40.0))
    row = P.pack(path)
    h_end = path.heading[-1]
    x = path.x[-1] + 3.0 * math.cos(h_end)
    y = path.y[-1] + 3.0 * math.sin(h_end)
    j = P.global_nearest_index(row, x, y)
    j, out = errors(row, x, y, h_end, j)
    assert j == path.n - 2
    assert out[P.PATH_PROGRESS] == pytest.approx(path.length + 3.0, abs=1e-9)
    assert abs(out[P.PATH_CROSS_TRACK]) < 1e-9
    h0 = path.heading[0]
    j, out = errors(row, -math.cos(h0), -math.sin(h0), h0, 0)
    assert j == 0 and out[P.PATH_PROGRESS] == pytest.approx(-1.0, abs=1e-12)


def test_pose_beyond_the_centre_of_curvature_stays_finite():
    """Further left of a turn than its radius (beyond the centre), the arc projection is
    undefined: the chord is used instead, and the results stay finite."""
    row = P.pack(P.path_from_waypoints(P.circle_waypoints(5.0)))
    for x, y in ((0.0, 5.0), (0.0, 6.0), (0.3, 9.0)):
        j, out = errors(row, x, y, 0.0, 0)
        assert np.all(np.isfinite(out))
        assert -row[P.PATH_BEHIND] <= j <= row[P.PATH_AHEAD]


# --------------------------------------------------------------------------- curvature


def test_curvature_at_interpolates_and_holds_the_ends():
    path = P.random_path(np.random.default_rng(4), 30.0)
    row = P.pack(path, capacity=path.n + 10)
    for s in np.linspace(0.0, path.length, 777):
        assert P.curvature_at(row, s) == pytest.approx(np.interp(s, path.s, path.curvature),
                                                       abs=1e-12)
    assert P.curvature_at(row, -5.0) == path.curvature[0]
    assert P.curvature_at(row, path.length + 5.0) == path.curvature[-1]
    circle = P.pack(P.path_from_waypoints(P.circle_waypoints(5.0)))
    for s in (-3.0, 0.0, 10.0, 31.4, 100.0):
        assert P.curvature_at(circle, s) == pytest.approx(0.2, abs=2e-3)


# --------------------------------------------------------------------------- construction


def test_shapes_stay_within_the_default_curvature_bound():
    for waypoints in (P.circle_waypoints(), P.figure_eight_waypoints(),
                      P.sine_lane_waypoints()):
        path = P.path_from_waypoints(waypoints)
        assert path.max_abs_curvature <= 0.3
        assert path.ds <= P.DEFAULT_DS
        assert np.allclose(np.hypot(np.diff(path.x), np.diff(path.y)), path.ds, rtol=1e-4)
    sine = P.path_from_waypoints(P.sine_lane_waypoints(1.0, 20.0, 100.0))
    assert np.allclose(sine.y, np.sin(2 * math.pi * sine.x / 20.0), atol=1e-4)


def test_s_bend_is_two_mirrored_bends_at_its_radius():
    """The S-bend against its closed form: with (nearly) no ramps it is two quarter
    circles of radius R between straights, so it ends at (lead + 2 R + tail, 2 R); with
    the default ramps it still ends heading +x, on the same tail line within the ramps'
    length, and the spline through it reaches curvature +-1/R."""
    radius, lead, tail = 6.0, 4.0, 30.0
    arcs = P.s_bend_waypoints(radius, math.pi / 2, lead, 1e-9, tail)
    assert np.array_equal(arcs[0], [0.0, 0.0])
    np.testing.assert_allclose(arcs[-1], [lead + 2 * radius + tail, 2 * radius], atol=1e-6)
    waypoints = P.s_bend_waypoints(radius, math.pi / 2, lead, 2.0, tail)
    assert np.allclose(np.hypot(*np.diff(waypoints, axis=0).T), 0.25, rtol=0.01)
    assert waypoints[-1, 1] == pytest.approx(waypoints[-2, 1], abs=1e-9)  # heading +x
    assert 2 * radius < waypoints[-1, 1] < 2 * radius + 2 * 2.0
    path = P.path_from_waypoints(waypoints)
    assert path.max_abs_curvature == pytest.approx(1.0 / radius, rel=0.02)
    assert path.curvature.max() == pytest.approx(-path.curvature.min(), rel=0.02)
    with pytest.raises(ValueError, match="ramp_length must be <= turn \\* radius"):
        P.s_bend_waypoints(radius=1.0, turn=0.5, ramp_length=2.0)
    with pytest.raises(ValueError, match="radius must be"):
        P.s_bend_waypoints(radius=0.0)


def numpy_integrate_curvature(knots_s, knots_k, heading0, n_segments, ds):
    """An independent reference for ``integrate_curvature``, vectorised with numpy (the
    module's implementation before the compiled one): interp for the curvature, the
    trapezoid integrals at the knots plus the piece's quadratic for the heading, cumsum of
    the arc chords for the position."""
    knots_s = np.asarray(knots_s, dtype=np.float64)
    knots_k = np.asarray(knots_k, dtype=np.float64)
    s = np.arange(n_segments + 1) * ds
    curvature = np.interp(s, knots_s, knots_k)
    widths = np.diff(knots_s)
    at_knots = np.concatenate([[0.0], np.cumsum(0.5 * widths * (knots_k[1:] + knots_k[:-1]))])
    piece = np.clip(np.searchsorted(knots_s, s, side="right") - 1, 0, len(knots_s) - 2)
    into = s - knots_s[piece]
    slope = np.divide(knots_k[piece + 1] - knots_k[piece], widths[piece],
                      out=np.zeros_like(into), where=widths[piece] > 0)
    heading = heading0 + at_knots[piece] + knots_k[piece] * into + 0.5 * slope * into**2
    turn = np.diff(heading)
    chord = ds * np.sinc(turn / (2.0 * np.pi))
    middle = heading[:-1] + 0.5 * turn
    x = np.concatenate([[0.0], np.cumsum(chord * np.cos(middle))])
    y = np.concatenate([[0.0], np.cumsum(chord * np.sin(middle))])
    return x, y, heading, curvature


@pytest.mark.parametrize("seed", range(6))
def test_compiled_integration_equals_the_numpy_reference_and_plain_python(seed):
    """Random knots with repeated ones (zero-width pieces), samples past the last knot and
    a nonzero initial heading: the compiled kernel equals the numpy reference to rounding,
    and the same source run as plain Python."""
    rng = np.random.default_rng(seed)
    widths = rng.uniform(0.0, 4.0, 12) * (rng.random(12) > 0.3)
    knots_s = np.concatenate([[0.0], np.cumsum(widths)])
    knots_k = rng.uniform(-0.5, 0.5, knots_s.size) * (rng.random(knots_s.size) > 0.2)
    ds, heading0 = 0.1, float(rng.uniform(-3.0, 3.0))
    n_segments = math.ceil(knots_s[-1] / ds) + 7
    compiled = P._integrate_curvature(knots_s, knots_k, heading0, n_segments, ds)
    reference = numpy_integrate_curvature(knots_s, knots_k, heading0, n_segments, ds)
    plain = np.empty((4, n_segments + 1))
    P.integrate_curvature(knots_s, knots_k, heading0, ds, plain)  # the plain-Python source
    for got, want, again in zip(compiled, reference, plain, strict=True):
        np.testing.assert_allclose(got, want, rtol=0.0, atol=1e-12)
        np.testing.assert_allclose(got, again, rtol=0.0, atol=1e-12)
    # heading and curvature are numpy's arithmetic exactly; x and y differ by libm's sine
    # and cosine against numpy's
    np.testing.assert_array_equal(compiled[2], reference[2])
    np.testing.assert_array_equal(compiled[3], reference[3])


@pytest.mark.parametrize("seed", range(8))
def test_the_resets_row_is_the_packed_random_path(seed):
    """random_path_row (the env's reset) is pack(random_path(...)) bit for bit, and leaves
    the generator where random_path leaves it."""
    a, b = np.random.default_rng(seed), np.random.default_rng(seed)
    row = P.random_path_row(a, 80.0, 0.3, 0.1, P.capacity_for(120.0, 0.1))
    packed = P.pack(P.random_path(b, 80.0, 0.3, 0.1), P.capacity_for(120.0, 0.1))
    assert np.array_equal(row, packed)
    assert a.random() == b.random()
    with pytest.raises(ValueError, match="capacity must be >= the path's 801 samples"):
        P.random_path_row(a, 80.0, 0.3, 0.1, 800)


def test_constant_curvature_integrates_to_the_circle():
    """k = 1 / r from s = 0: the samples lie on the circle through the origin, centre (0, r),
    heading s / r, to rounding."""
    radius, ds = 4.0, 0.1
    x, y, heading, curvature = P._integrate_curvature([0.0, 100.0], [0.25, 0.25], 0.0, 600, ds)
    s = np.arange(601) * ds
    np.testing.assert_allclose(heading, s / radius, atol=1e-12)
    np.testing.assert_allclose(x, radius * np.sin(s / radius), atol=1e-10)
    np.testing.assert_allclose(y, radius * (1.0 - np.cos(s / radius)), atol=1e-10)
    assert np.all(curvature == 0.25)


def test_random_path_is_reproducible_and_consistent():
    a = P.random_path(np.random.default_rng(5), 100.0)
    b = P.random_path(np.random.default_rng(5), 100.0)
    assert np.array_equal(a.x, b.x) and np.array_equal(a.curvature, b.curvature)
    assert a.start_pose == (0.0, 0.0, 0.0)
    assert a.length >= 100.0 and a.ds == 0.05
    assert a.max_abs_curvature <= 0.3
    # Chords follow the headings (to the quadrature difference max_sharpness ds^2 / 12 on
    # the ramps), and heading changes follow the curvature.
    chord = np.arctan2(np.diff(a.y), np.diff(a.x))
    mean_heading = 0.5 * (a.heading[1:] + a.heading[:-1])
    assert np.allclose(wrap_vector(chord - mean_heading), 0, atol=0.1 * 0.05**2 / 12 + 1e-7)
    # (exactly on the ramps; within max_sharpness ds / 8 where a ramp starts or ends
    # between two samples)
    turn = np.diff(a.heading) / a.ds
    assert np.allclose(turn, 0.5 * (a.curvature[1:] + a.curvature[:-1]), atol=0.1 * 0.05 / 8)


def wrap_vector(angles):
    return angles - 2 * np.pi * np.floor((angles + np.pi) / (2 * np.pi))


def test_short_waypoint_path_is_extended_straight():
    path = P.path_from_waypoints([[0, 0], [2, 1], [4, 0]], min_length=30.0)
    assert path.length >= 30.0
    tail = path.s > 4.7
    assert np.allclose(path.curvature[tail], 0.0, atol=1e-9)
    assert np.allclose(path.heading[tail], path.heading[-1])
    assert P.extend_path(path, 10.0) is path


def test_pack_layout():
    path = P.path_from_waypoints(P.sine_lane_waypoints(length=20.0))
    capacity = P.capacity_for(25.0)
    row = P.pack(path, capacity)
    assert row.shape == (P.row_length(capacity),) and row.dtype == np.float64
    assert P.row_length(capacity) == P.PATH_HEADER + P.PATH_N_BLOCKS * capacity
    assert row[P.PATH_N] == path.n and row[P.PATH_DS] == path.ds
    assert row[P.PATH_CLOSED] == 0.0 and row[P.PATH_LENGTH] == path.length
    assert row[P.PATH_CAPACITY] == capacity
    for block, values in ((P.PATH_X, path.x), (P.PATH_Y, path.y),
                          (P.PATH_HEADING, path.heading), (P.PATH_CURVATURE, path.curvature)):
        for i in (0, 1, path.n // 2, path.n - 1):  # value `block` of sample i, as documented
            assert row[P.PATH_HEADER + P.PATH_N_BLOCKS * i + block] == values[i]
        assert np.array_equal(P.sample_table(row)[:, block], values)
    assert not row[P.PATH_HEADER + P.PATH_N_BLOCKS * path.n:].any()  # unused samples: zero
    # Every constant a kernel names is exported for the code generator; no bare indices.
    for function in P.PATH_KERNELS:
        source = inspect.getsource(function)
        for name in re.findall(r"\b(?:N_)?PATH_[A-Z_]+\b", source):
            if name != "PATH_KERNELS":
                assert name in P.PATH_CONSTANTS, name
        assert not re.search(r"row\[\s*\d", source)
        assert not re.search(r"out\[\s*\d", source)
    assert len(set(P.PATH_CONSTANTS.values()) & set(range(P.PATH_HEADER))) == P.PATH_HEADER


# --------------------------------------------------------------------------- bad input


@pytest.mark.parametrize("waypoints, message", [
    ([[0.0, 0.0], [np.nan, 1.0]], "waypoints must be finite"),
    ([[0.0, 0.0]], "waypoints must have at least 2 points"),
    ([[0.0, 0.0], [1.0, 1.0], [1.0, 1.0]], "waypoints: consecutive points must be distinct"),
    (np.zeros((4, 3)), r"waypoints must be an \(n, 2\) array"),
    ([0.0, 1.0, 2.0], r"waypoints must be an \(n, 2\) array"),
    ([[0.0, 0.0], [1.0, np.inf]], "waypoints must be finite"),
    ([["a", "b"], ["c", "d"]], "waypoints must be an"),
])
def test_bad_waypoints(waypoints, message):
    with pytest.raises(ValueError, match=message):
        P.path_from_waypoints(waypoints)


@pytest.mark.parametrize("value", [0.0, -0.3, np.nan, np.inf])
def test_bad_max_curvature(value):
    with pytest.raises(ValueError, match="max_curvature must be a finite number > 0"):
        P.random_path(np.random.default_rng(0), 10.0, max_curvature=value)


def test_other_bad_arguments():
    with pytest.raises(ValueError, match="ds must be"):
        P.path_from_waypoints([[0, 0], [1, 0]], ds=0.0)
    with pytest.raises(ValueError, match="length must be"):
        P.random_path(np.random.default_rng(0), -1.0)
    with pytest.raises(ValueError, match="rng must be"):
        P.random_path(0, 10.0)
    with pytest.raises(ValueError, match="capacity must be >="):
        P.pack(P.path_from_waypoints([[0, 0], [10, 0]]), capacity=10)
    with pytest.raises(ValueError, match="closed path must have at least 3 distinct"):
        P.path_from_waypoints([[0, 0], [1, 0], [0, 0]])
    with pytest.raises(ValueError, match="radius must be"):
        P.circle_waypoints(radius=-1.0)
    with pytest.raises(ValueError, match="closed must be None, True or False"):
        P.path_from_waypoints([[0, 0], [1, 0]], closed="yes")
    with pytest.raises(ValueError, match="SampledPath.s must be i \\* ds"):
        P.SampledPath([0, 1, 2], [0, 0, 0], [0, 0, 0], [0, 0, 0], [0, 1, 3], 1.0, 2.0)
    with pytest.raises(ValueError, match="path must be a SampledPath"):
        P.pack(np.zeros((3, 2)))
    with pytest.raises(ValueError, match="window_ahead must be"):
        P.pack(P.path_from_waypoints([[0, 0], [1, 0]]), window_ahead=0.0)
    with pytest.raises(ValueError, match="min_length must be"):
        P.path_from_waypoints([[0, 0], [1, 0]], min_length=np.nan)


# --------------------------------------------------------------------------- numba


def test_numba_kernels_equal_plain_python(compiled):
    rng = np.random.default_rng(6)
    rows = [P.pack(p, capacity=2100) for p in (
        P.random_path(rng, 100.0),
        P.path_from_waypoints(P.figure_eight_waypoints()),
        P.path_from_waypoints(P.circle_waypoints(5.0)),
        P.path_from_waypoints([[0.0, 0.0], [3.0, 4.0]]),
    )]
    for row in rows:
        n = int(row[P.PATH_N])
        j_plain = j_numba = 0
        for i in range(0, 3 * n, 7):
            k = min(i, n - 1) if row[P.PATH_CLOSED] == 0.0 else i % n
            x = P.sample_table(row)[k, P.PATH_X] + rng.uniform(-1, 1)
            y = P.sample_table(row)[k, P.PATH_Y] + rng.uniform(-1, 1)
            theta = rng.uniform(-7, 7)
            plain = np.zeros(P.N_PATH_ERRORS)
            fast = np.zeros(P.N_PATH_ERRORS)
            j_plain = P.path_errors(row, x, y, theta, j_plain, plain)
            j_numba = compiled.path_errors(row, x, y, theta, j_numba, fast)
            assert j_plain == j_numba
            np.testing.assert_allclose(fast, plain, rtol=0, atol=1e-12)
            s = rng.uniform(-5, 120)
            assert compiled.curvature_at(row, s) == pytest.approx(P.curvature_at(row, s),
                                                                  abs=1e-15)
        assert compiled.global_nearest_index(row, 1.0, 2.0) == P.global_nearest_index(
            row, 1.0, 2.0)
    # The batched entry point.
    table = np.stack(rows)
    poses = rng.uniform(-1, 1, (len(rows), 3))
    indices = np.zeros(len(rows), dtype=np.int64)
    out = np.zeros((len(rows), P.N_PATH_ERRORS))
    compiled.path_errors_batch(table, poses, indices, out)
    for r, row in enumerate(rows):
        j, expected = errors(row, *poses[r], 0)
        assert indices[r] == j
        np.testing.assert_allclose(out[r], expected, rtol=0, atol=1e-12)
