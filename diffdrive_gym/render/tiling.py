"""Frames side by side: one picture of a vector env's robots."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from diffdrive_gym.validation import positive_integer


def tile_frames(frames: Sequence[np.ndarray], columns: int, *, gap: int = 0,
                fill: int = 255) -> np.ndarray:
    """Frames of equal shape (H, W, 3) uint8 in a grid, row by row (for vector envs).

    Args:
        frames: at least one frame; all of the same shape (H, W, 3) and dtype uint8.
        columns: frames per row, >= 1; more columns than frames means one row of all frames.
        gap: pixels between neighbouring frames, >= 0.
        fill: grey level (0..255) of the gaps and of the empty cells of the last row.

    Returns:
        uint8 (rows H + (rows - 1) gap, cols W + (cols - 1) gap, 3), with
        cols = min(columns, len(frames)) and rows = ceil(len(frames) / cols).
    """
    columns = positive_integer("columns", columns, 1)
    gap = positive_integer("gap", gap, 0)
    fill = positive_integer("fill", fill, 0)
    if fill > 255:
        raise ValueError(f"fill must be an integer in 0..255, got {fill!r}")
    frames = [np.asarray(frame) for frame in frames]
    if not frames:
        raise ValueError("frames must hold at least one frame, got an empty sequence")
    shape = frames[0].shape
    if len(shape) != 3 or shape[2] != 3:
        raise ValueError(f"frames must have shape (H, W, 3), got {shape}")
    for index, frame in enumerate(frames):
        if frame.shape != shape or frame.dtype != np.uint8:
            raise ValueError(f"frames[{index}] must be uint8 {shape} like frames[0], "
                             f"got {frame.dtype} {frame.shape}")
    cols = min(columns, len(frames))
    rows = -(-len(frames) // cols)
    height, width = shape[:2]
    grid = np.full((rows * height + (rows - 1) * gap, cols * width + (cols - 1) * gap, 3),
                   fill, dtype=np.uint8)
    for index, frame in enumerate(frames):
        row, col = divmod(index, cols)
        top, left = row * (height + gap), col * (width + gap)
        grid[top:top + height, left:left + width] = frame
    return grid
