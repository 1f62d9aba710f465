"""The renderer draws what it is given: robot, wheels, line, trail; frames and a window."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap

os.environ["SDL_VIDEODRIVER"] = "dummy"
os.environ["SDL_AUDIODRIVER"] = "dummy"
os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")

import numpy as np  # noqa: E402
import pygame  # noqa: E402
import pytest  # noqa: E402
from gymnasium.error import DependencyNotInstalled  # noqa: E402

from diffdrive_gym.engine.shapes import DirectedLine, Reading  # noqa: E402
from diffdrive_gym.render import Renderer, Window, tile_frames  # noqa: E402
from diffdrive_gym.render import palette as render  # noqa: E402

W, R = 0.6, 0.15  # m, the post's half wheel base and wheel radius
PPM = 80.0  # pixels per metre (the default)
HEIGHT, WIDTH = 400, 600


def draw(renderer: Renderer, **changes) -> np.ndarray | None:
    """One frame of the robot at the origin facing +x, the line the x-axis, unless changed
    (``line_point``, ``line_heading`` make the line shape, ``cross_track_error`` and
    ``speed`` the readout)."""
    args = dict(pose=(0.0, 0.0, 0.0), wheel_angles=(0.0, 0.0), line_point=(0.0, 0.0),
                line_heading=0.0, half_width=W, wheel_radius=R, cross_track_error=0.0,
                speed=2.0)
    args.update(changes)
    args["shapes"] = [DirectedLine(args.pop("line_point"), args.pop("line_heading"))]
    args["readout"] = [Reading("cross-track", args.pop("cross_track_error"), "+.3f", "m"),
                       Reading("speed", args.pop("speed"), ".2f", "m/s")]
    return renderer.draw(**args)


def near(frame: np.ndarray, colour: tuple[int, int, int], tolerance: int = 6) -> np.ndarray:
    """Mask (H, W) of the pixels within ``tolerance`` of ``colour`` in every channel."""
    return np.all(np.abs(frame.astype(int) - np.array(colour)) <= tolerance, axis=2)


@pytest.fixture
def renderer():
    r = Renderer("rgb_array", render_fps=20)
    yield r
    r.close()


def test_frames_are_uint8_height_by_width_by_3(renderer):
    frame = draw(renderer)
    assert frame.shape == (HEIGHT, WIDTH, 3) and frame.dtype == np.uint8
    small = Renderer("rgb_array", 20, width=320, height=240, supersample=1)
    assert draw(small).shape == (240, 320, 3)


def test_same_inputs_give_identical_frames():
    frames = [draw(Renderer("rgb_array", 20), pose=(1.0, 0.2, 0.3), time=1.0) for _ in range(2)]
    np.testing.assert_array_equal(frames[0], frames[1])


@pytest.mark.parametrize("pose", [(0.3, 0.0, 0.0), (0.0, 0.0, 0.4)])
def test_frames_change_as_the_pose_changes(renderer, pose):
    before = draw(renderer)
    renderer.reset()
    assert not np.array_equal(before, draw(renderer, pose=pose))


@pytest.mark.parametrize("wheel, hub_row", [(0, HEIGHT / 2 + W * PPM), (1, HEIGHT / 2 - W * PPM)])
def test_turning_a_wheel_changes_only_that_wheel(renderer, wheel, hub_row):
    """Wheel 1 sits at -w R.y (below Cw on screen when facing +x), wheel 2 at +w R.y."""
    before = draw(renderer)
    renderer.reset()
    angles = [0.0, 0.0]
    angles[wheel] = 0.2
    changed = np.any(draw(renderer, wheel_angles=angles) != before, axis=2)
    rows, cols = np.nonzero(changed)
    assert rows.size > 0
    assert np.all(np.abs(rows - hub_row) <= 10)  # the wheel is 0.15 m = 12 px thick
    assert np.all(np.abs(cols - WIDTH / 2) <= R * PPM + 4)  # and 2r = 24 px long


def test_the_line_is_drawn_where_it_is(renderer):
    frame = draw(renderer, pose=(0.0, 0.5, 0.0))  # the x-axis is 0.5 m = 40 px below Cw
    rows = np.nonzero(near(frame, render.LINE_COLOUR))[0]
    assert rows.size > 500
    assert abs(np.median(rows) - (HEIGHT / 2 + 40)) <= 2
    vertical = draw(renderer, line_point=(1.0, 0.0), line_heading=np.pi / 2)
    cols = np.nonzero(near(vertical, render.LINE_COLOUR))[1]
    assert abs(np.median(cols) - (WIDTH / 2 + PPM)) <= 2


def test_a_line_out_of_view_gets_a_pointer_not_a_stripe(renderer):
    mask = near(draw(renderer, pose=(0.0, 10.0, 0.0)), render.LINE_COLOUR)
    assert 0 < mask.sum() < 500  # the arrow at the edge, no line across the view
    rows = np.nonzero(mask)[0]
    assert rows.min() > HEIGHT / 2  # below the robot, towards the line


def test_the_trail_grows_is_bounded_and_is_cleared_by_reset():
    renderer = Renderer("rgb_array", 20, trail_length=30)
    no_trail = Renderer("rgb_array", 20, trail_length=0)
    trail_pixels = []
    for k in range(40):
        pose = (0.05 * k, 0.5 + 0.02 * k, 0.4)
        trail_pixels.append(np.any(draw(renderer, pose=pose) != draw(no_trail, pose=pose),
                                   axis=2).sum())
    assert len(renderer.trail) == 30 and len(no_trail.trail) == 0
    np.testing.assert_allclose(renderer.trail[-1], (0.05 * 39, 0.5 + 0.02 * 39))
    np.testing.assert_allclose(renderer.trail[0], (0.05 * 10, 0.5 + 0.02 * 10))
    assert trail_pixels[0] == 0
    assert trail_pixels[10] < trail_pixels[20] < trail_pixels[29]  # it grows ...
    assert trail_pixels[39] == pytest.approx(trail_pixels[29], rel=0.1)  # ... up to 30 points
    renderer.reset()
    assert len(renderer.trail) == 0
    np.testing.assert_array_equal(draw(renderer), draw(no_trail))


def test_a_non_finite_state_is_drawn_without_the_robot(renderer):
    draw(renderer, pose=(1.0, 0.0, 0.0))
    frame = draw(renderer, pose=(np.nan, 0.0, 0.0), cross_track_error=np.nan, speed=np.inf)
    assert frame.shape == (HEIGHT, WIDTH, 3)
    assert len(renderer.trail) == 1  # the non-finite pose is not remembered
    assert near(frame, render.BODY_COLOUR, tolerance=2).sum() == 0


def test_the_readout_shows_the_numbers(renderer):
    assert renderer.has_text
    a = draw(renderer, speed=1.0, time=0.5, title="env 0")
    renderer.reset()
    b = draw(renderer, speed=2.5, time=0.5, title="env 0")
    rows, cols = np.nonzero(np.any(a != b, axis=2))
    assert rows.size > 0 and rows.max() < 120 and cols.max() < 250  # only in the panel


def test_a_frame_without_readout_has_no_panel(renderer):
    bare = renderer.draw((0.0, 0.0, 0.0), (0.0, 0.0), [DirectedLine((0.0, 0.0), 0.0)])
    renderer.reset()
    panel = draw(renderer)
    rows, cols = np.nonzero(np.any(bare != panel, axis=2))
    assert rows.size > 0 and rows.max() < 120 and cols.max() < 250  # only the panel differs
    assert near(bare[:60, :60], render.PANEL_EDGE, tolerance=1).sum() == 0


def test_without_fonts_there_is_no_text_but_no_crash(monkeypatch):
    class MissingFont:  # what pygame puts in place of a module that failed to import
        def __getattr__(self, name):
            raise NotImplementedError("font module not available")

    monkeypatch.setattr(pygame, "font", MissingFont())
    renderer = Renderer("rgb_array", 20)
    assert not renderer.has_text
    a = draw(renderer, speed=1.0)
    renderer.reset()
    np.testing.assert_array_equal(a, draw(renderer, speed=2.5))


def test_tile_frames_lays_frames_out_row_by_row():
    frames = [np.full((4, 6, 3), k, dtype=np.uint8) for k in range(5)]
    grid = tile_frames(frames, 3)
    assert grid.shape == (8, 18, 3) and grid.dtype == np.uint8
    assert grid[0, 0, 0] == 0 and grid[0, 6, 0] == 1 and grid[4, 0, 0] == 3
    assert grid[4, 6, 0] == 4 and np.all(grid[4:, 12:] == 255)  # empty cell
    assert tile_frames(frames, 10).shape == (4, 30, 3)
    assert tile_frames(frames[:1], 2).shape == (4, 6, 3)
    gapped = tile_frames(frames, 2, gap=2, fill=0)
    assert gapped.shape == (3 * 4 + 2 * 2, 2 * 6 + 2, 3)


@pytest.mark.parametrize("frames, columns, field", [
    ([], 2, "frames"),
    ([np.zeros((4, 6, 3), np.uint8)], 0, "columns"),
    ([np.zeros((4, 6, 3), np.uint8), np.zeros((4, 5, 3), np.uint8)], 2, r"frames\[1\]"),
    ([np.zeros((4, 6, 3), np.float32)], 1, r"frames\[0\]"),
    ([np.zeros((4, 6), np.uint8)], 1, "frames"),
])
def test_tile_frames_rejects_bad_input(frames, columns, field):
    with pytest.raises(ValueError, match=field):
        tile_frames(frames, columns)


def test_human_mode_opens_shows_and_closes_a_window():
    renderer = Renderer("human", render_fps=1000)
    assert draw(renderer) is None
    assert pygame.display.get_init() and pygame.display.get_surface().get_size() == (600, 400)
    assert draw(renderer, pose=(0.1, 0.0, 0.0)) is None
    renderer.close()
    assert not pygame.display.get_init()
    renderer.close()  # twice is fine


def test_closing_the_window_stops_drawing_without_error():
    renderer = Renderer("human", render_fps=1000)
    draw(renderer)
    pygame.event.post(pygame.event.Event(pygame.QUIT))
    assert draw(renderer) is None
    assert not pygame.display.get_init()
    assert draw(renderer) is None and not pygame.display.get_init()
    renderer.close()


def test_a_window_shows_any_frame():
    window = Window(render_fps=1000)
    assert window.show(np.zeros((40, 60, 3), np.uint8))
    assert window.is_open and pygame.display.get_surface().get_size() == (60, 40)
    with pytest.raises(ValueError, match="frame"):
        window.show(np.zeros((40, 60), np.uint8))
    window.close()
    assert not window.is_open


@pytest.mark.parametrize("kwargs, field", [
    ({"render_mode": "ansi"}, "render_mode"),
    ({"render_mode": None}, "render_mode"),
    ({"render_fps": 0}, "render_fps"),
    ({"render_fps": float("nan")}, "render_fps"),
    ({"width": 10}, "width"),
    ({"height": 100.5}, "height"),
    ({"pixels_per_metre": -1.0}, "pixels_per_metre"),
    ({"trail_length": -1}, "trail_length"),
    ({"supersample": 8}, "supersample"),
])
def test_bad_constructor_arguments_raise_value_error(kwargs, field):
    args = {"render_mode": "rgb_array", "render_fps": 20, **kwargs}
    with pytest.raises(ValueError, match=field):
        Renderer(**args)


@pytest.mark.parametrize("changes, field", [
    ({"pose": (0.0, 0.0)}, "pose"),
    ({"wheel_angles": "ab"}, "wheel_angles"),
    ({"line_point": (np.nan, 0.0)}, "DirectedLine.point"),
    ({"line_heading": np.inf}, "DirectedLine.heading"),
    ({"half_width": 0.0}, "half_width"),
    ({"wheel_radius": -0.1}, "wheel_radius"),
    ({"wheel_thickness": 0.0}, "wheel_thickness"),
    ({"speed": "fast"}, "speed"),
])
def test_bad_draw_arguments_raise_value_error(renderer, changes, field):
    with pytest.raises(ValueError, match=field):
        draw(renderer, **changes)
    assert draw(renderer).shape == (HEIGHT, WIDTH, 3)  # still works after the error


def test_missing_pygame_gives_an_install_hint(monkeypatch):
    monkeypatch.setitem(sys.modules, "pygame", None)
    with pytest.raises(DependencyNotInstalled, match=r"diffdrive-gym\[render\]"):
        Renderer("rgb_array", 20)


def test_rgb_array_needs_no_display_and_pygame_is_imported_lazily():
    """In a fresh process with no SDL_VIDEODRIVER and no X display."""
    code = textwrap.dedent("""
        import sys
        import diffdrive_gym.render as render
        from diffdrive_gym.engine.shapes import DirectedLine
        assert "pygame" not in sys.modules
        frame = render.Renderer("rgb_array", 20).draw(
            (0, 0, 0), (0, 0), [DirectedLine((0, 0), 0.0)], 0.6, 0.15, time=0.0)
        import pygame
        assert frame.shape == (400, 600, 3) and not pygame.display.get_init()
        print("ok")
    """)
    env = {k: v for k, v in os.environ.items()
           if k not in ("SDL_VIDEODRIVER", "DISPLAY", "WAYLAND_DISPLAY")}
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [root, env.get("PYTHONPATH")]))
    result = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                            text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "ok"
