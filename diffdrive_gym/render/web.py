"""The browser pages' drawing and files: what ``draw.js`` is given, and writing a page.

- :func:`drawing_shapes`: a task's ``drawing(geometry)`` keywords as the shapes ``draw.js``
  draws (``SHAPE_WRITERS`` here, ``SHAPES`` there: a new kind of shape is one entry in
  each); :func:`robot_shape` the robot's drawn size; :func:`layout_palette` the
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

SHAPE_WRITERS: dict[str, Callable[[Mapping[str, Any]], dict[str, Any]]] = {}
"""drawing key -> the writer of its shape for ``draw.js`` (``SHAPES`` there draws each
kind): a task that draws something new adds a writer here and a drawer there."""


def _shape(key: str) -> Callable:
    def register(writer: Callable) -> Callable:
        SHAPE_WRITERS[key] = writer
        return writer
    return register


@_shape("line_point")
def _line(drawing: Mapping[str, Any]) -> dict[str, Any]:
    x, y = (float(v) for v in drawing["line_point"])
    return {"shape": "line", "point": [x, y], "heading": float(drawing["line_heading"])}


@_shape("path_points")
def _path(drawing: Mapping[str, Any]) -> dict[str, Any]:
    points = np.asarray(drawing["path_points"], dtype=np.float64)
    return {"shape": "polyline", "points": float64_base64(points.ravel()),
            "closed": bool(np.allclose(points[0], points[-1], atol=0.2))}


_DRAWN_WITH = {"line_heading": "line_point"}
"""Keys drawn by another key's shape."""


def drawing_shapes(drawing: Mapping[str, Any]) -> list[dict[str, Any]]:
    """The shapes ``draw.js`` draws for a task's ``drawing(geometry)`` keywords; a key
    with no writer raises ValueError naming it."""
    shapes = []
    for key in drawing:
        if key in _DRAWN_WITH:
            continue
        if key not in SHAPE_WRITERS:
            raise ValueError(f"the page cannot draw {key!r}: add a writer to "
                             "diffdrive_gym.render.web.SHAPE_WRITERS and its shape to draw.js")
        shapes.append(SHAPE_WRITERS[key](drawing))
    return shapes


def robot_shape(params: Any) -> dict[str, float]:
    """The robot's drawn dimensions (m): half wheel base, wheel radius and thickness, d."""
    return {"w": params.w, "r": params.r, "t_w": params.t_w, "d": params.d}


_PALETTE = {"background": "BACKGROUND", "grid": "GRID_COLOUR", "line": "LINE_COLOUR",
            "trail": "TRAIL_COLOUR", "body": "BODY_COLOUR", "body_edge": "BODY_EDGE",
            "body_mark": "BODY_MARK", "shadow": "SHADOW_COLOUR", "wheel": "WHEEL_COLOUR",
            "tread": "TREAD_COLOUR", "text": "TEXT_COLOUR"}


def layout_palette() -> dict[str, list[int]]:
    """The renderer's colours (RGB), so the pages draw as ``render_mode="rgb_array"`` does."""
    from diffdrive_gym.render import renderer

    return {key: list(getattr(renderer, name)) for key, name in _PALETTE.items()}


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
