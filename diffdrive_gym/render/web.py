"""The browser pages' drawing and files: what ``draw.js`` is given, and writing a page.

- :func:`drawing_shapes`: a task's ``drawing(geometry)`` keywords as the shapes ``draw.js``
  draws (``SHAPE_WRITERS`` here, ``SHAPES`` there: a new kind of shape is one entry in
  each); :func:`readout_rows` the task's readout as declarations (what the pages' readout
  and plots show); :func:`robot_shape` the robot's drawn size; :func:`layout_palette` the
  renderer's colours, so the pages look like ``render_mode="rgb_array"``;
- :func:`float64_base64` / :func:`float32_base64`: arrays for the pages' scripts;
- :func:`write_files`: a page's files, each written atomically; :data:`ASSETS` the
  static ones (``diffdrive.js`` the runtime, ``draw.js``, the live page and the replay
  page, ``wasm.js``).

The envs' JavaScript (model, translated step, settings) is built by
:mod:`diffdrive_gym.export.web`; the live site by :mod:`diffdrive_zoo.web`; replays by
:mod:`diffdrive_gym.render.replay`.
"""

from __future__ import annotations

import base64
import functools
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from diffdrive_gym.cache import write_atomically

ASSETS = Path(__file__).resolve().parent / "assets"
"""The page's static files (package data)."""


def float64_base64(values: Any) -> str:
    """float64 values as base64 of their little-endian bytes (``diffdrive.decodeFloat64``)."""
    return base64.b64encode(np.ascontiguousarray(values, dtype="<f8").tobytes()).decode()


def float32_base64(values: Any) -> str:
    """float32 values as base64 (``diffdrive.decodeFloat32``)."""
    return base64.b64encode(np.ascontiguousarray(values, dtype="<f4").tobytes()).decode()


# Drawing -------------------------------------------------------------------------------

def _line(shape: Any) -> dict[str, Any]:
    return {"shape": "line", "point": [float(v) for v in shape.point],
            "heading": float(shape.heading)}


def _polyline(shape: Any) -> dict[str, Any]:
    points = np.asarray(shape.points, dtype=np.float64)
    return {"shape": "polyline", "points": float64_base64(points.ravel()),
            "closed": bool(np.allclose(points[0], points[-1], atol=0.2))}


def _pose(shape: Any) -> dict[str, Any]:
    return {"shape": "pose", "pose": [shape.x, shape.y, shape.theta], "radius": shape.radius}


SHAPE_WRITERS: dict[str, Callable[[Any], dict[str, Any]]] = {
    "DirectedLine": _line, "Polyline": _polyline, "PoseMarker": _pose}
"""Shape class name (:mod:`diffdrive_gym.engine.shapes`) -> the writer of its JSON for
``draw.js`` (``SHAPES`` there draws each kind): a new kind of shape is one entry in each."""


def drawing_shapes(shapes: Any) -> list[dict[str, Any]]:
    """The JSON ``draw.js`` draws for a task's ``shapes(geometry)``; a kind with no
    writer raises ValueError naming it."""
    out = []
    for shape in shapes:
        kind = type(shape).__name__
        if kind not in SHAPE_WRITERS:
            raise ValueError(f"the page cannot draw a {kind}: add a writer to "
                             "diffdrive_gym.render.web.SHAPE_WRITERS and its shape to draw.js")
        out.append(SHAPE_WRITERS[kind](shape))
    return out


def readout_rows(task: Any) -> list[dict[str, Any]]:
    """The task's readout rows (``task.readout(quantities)``) as declarations: each row's
    label, format spec, unit and the quantity it shows times a factor (e.g. rad -> deg),
    found by reading the readout of unit rows of quantities, so the pages show what the
    renderer's panel shows (``row.factor * info[row.quantity]``). A row that is not one
    quantity times a constant raises ValueError (the pages could not show it).
    Cached per task (the recorders ask at every reset)."""
    return [dict(row) for row in _readout_rows(task)]


@functools.lru_cache(maxsize=64)
def _readout_rows(task: Any) -> tuple[dict[str, Any], ...]:
    """The rows of :func:`readout_rows`, found once per task."""
    names = [q.name for q in task.QUANTITIES]
    zero = task.readout(np.zeros(len(names)))
    rows = []
    for k, reading in enumerate(zero):
        found = []
        for slot, name in enumerate(names):
            probe = np.zeros(len(names))
            probe[slot] = 1.0
            value = task.readout(probe)[k].value - reading.value
            if value != 0.0:
                probe[slot] = 2.0
                twice = task.readout(probe)[k].value - reading.value
                found.append((name, value, np.isclose(twice, 2.0 * value)))
        if len(found) != 1 or not found[0][2] or reading.value != 0.0:
            raise ValueError(f"{type(task).__name__}'s readout row {reading.label!r} is not "
                             "one quantity times a constant; the page cannot show it")
        name, factor, _ = found[0]
        rows.append({"label": reading.label, "quantity": name, "factor": factor,
                     "spec": reading.spec, "unit": reading.unit})
    return tuple(rows)


def robot_shape(params: Any) -> dict[str, float]:
    """The robot's drawn dimensions (m): half wheel base, wheel radius and thickness, d."""
    return {"w": params.w, "r": params.r, "t_w": params.t_w, "d": params.d}


_PALETTE = {"background": "BACKGROUND", "grid": "GRID_COLOUR", "line": "LINE_COLOUR",
            "trail": "TRAIL_COLOUR", "body": "BODY_COLOUR", "body_edge": "BODY_EDGE",
            "body_mark": "BODY_MARK", "shadow": "SHADOW_COLOUR", "wheel": "WHEEL_COLOUR",
            "tread": "TREAD_COLOUR", "text": "TEXT_COLOUR", "goal": "GOAL_COLOUR"}


def layout_palette() -> dict[str, list[int]]:
    """The renderer's colours (RGB), so the pages draw as ``render_mode="rgb_array"`` does."""
    from diffdrive_gym.render import palette

    return {key: list(getattr(palette, name)) for key, name in _PALETTE.items()}


def write_files(out_dir: str | Path, files: Mapping[str, str | bytes],
                assets: Iterable[str] = ()) -> list[Path]:
    """Write ``files`` (name -> text) and the static ``assets`` (names in :data:`ASSETS`)
    into ``out_dir`` (created), each atomically; returns the paths written."""
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise ValueError(f"out_dir {str(out)!r} exists and is not a directory")
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for name in assets:
        write_atomically(out / name, (ASSETS / name).read_bytes())
        written.append(out / name)
    for name, content in files.items():
        write_atomically(out / name, content)
        written.append(out / name)
    return written
