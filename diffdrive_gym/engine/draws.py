"""Draws from an env's numpy Generator as numpy makes them, without numpy's per-call
argument handling, which costs more than the draw itself: a vector env restarts many
episodes per step, each with a handful of draws (a path's reset makes about thirty)."""

from __future__ import annotations

import numpy as np


def uniform(rng: np.random.Generator, low: float, high: float) -> float:
    """``rng.uniform(low, high)`` bit for bit: ``low + (high - low)`` times the next double
    in [0, 1), numpy's own formula, in a third of the time. Bounds must be finite."""
    return low + (high - low) * rng.random()


def uniform_pair(rng: np.random.Generator, low: float, high: float) -> np.ndarray:
    """``rng.uniform(low, high, size=2)`` bit for bit, shape (2,)."""
    return low + (high - low) * rng.random(2)
