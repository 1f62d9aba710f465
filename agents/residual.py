"""Residual policy learning: a policy that corrects the LQR instead of replacing it.

The controller's action is the LQR's (:class:`agents.lqr.LQRAgent`, default design for
the env) plus a learned correction:

    base = LQR(obs)                                   in [-1, 1], the LQR's own integrators
    action = clip(base + scale * clip(r, -1, 1), -1, 1)
    r = policy(obs, base[, older commands])           the network's output, the residual

The LQR is :func:`make_base`'s: designed, like the LQR agent, for the env it runs in (its
nominal robot and hub-force law); the C export's is the one for its ``hub_force``.
The network sees the observation followed by ``base`` (the LQR's command, which depends
on its integrators, not on the observation alone) and then, with a command history
(:mod:`diffdrive_gym.integrations.command_history`), its own older *residuals*. A zero
residual is the LQR exactly, so training starts from a controller that already holds the line, has
integral action (no steady offset under motor mismatch) and tolerates latency, and PPO
learns only what improves on it (Johannink et al. 2019, "Residual reinforcement learning
for robot control"; Silver et al. 2018, "Residual policy learning").

Who runs it keeps the LQR: :class:`agents.residual_wrapper.LQRResidual` (an SB3
``VecEnvWrapper``, RL Zoo's ``vec_env_wrapper``) in training, :class:`agents.ppo.PPOAgent`
when it runs, the C export's ``diffdrive_ppo_step``; the ONNX export takes
``base_action`` as an input.
``model.json`` records ``{"base": "lqr", "scale": s}`` under ``residual``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

BASES: tuple[str, ...] = ("lqr", "move_to_pose")
"""The controllers a residual policy can correct (agent names: the LQR for the tracking
tasks, :class:`agents.move_to_pose.MoveToPoseAgent` for the parking task)."""
MAX_SCALE = 2.0
"""The largest residual scale: at 2 the residual can move the action across all of [-1, 1]."""


def check_scale(name: str, value: object) -> float:
    """``value`` as a residual scale in (0, MAX_SCALE], else ValueError naming ``name``."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not (
            math.isfinite(value) and 0.0 < value <= MAX_SCALE):
        raise ValueError(f"{name} must be a number in (0, {MAX_SCALE}], got {value!r}")
    return float(value)


def check_residual(name: str, value: Any) -> dict[str, Any] | None:
    """A ``residual`` metadata entry, ``{"base": "lqr", "scale": s}`` or None (a plain
    policy), validated; ValueError naming ``name`` otherwise."""
    if value is None:
        return None
    if not (isinstance(value, dict) and set(value) == {"base", "scale"}
            and value["base"] in BASES):
        raise ValueError(f"{name} must be None or {{'base': one of {list(BASES)}, "
                         f"'scale': number}}, got {value!r}")
    return {"base": value["base"], "scale": check_scale(f"{name}['scale']", value["scale"])}


def compose(base: np.ndarray, residual: np.ndarray, scale: float) -> np.ndarray:
    """The applied action clip(base + scale * clip(residual, -1, 1), -1, 1), float32,
    for actions of any matching shape (..., 2)."""
    residual = np.clip(np.asarray(residual, dtype=np.float32), -1.0, 1.0)
    total = np.asarray(base, dtype=np.float32) + np.float32(scale) * residual
    return np.clip(total, -1.0, 1.0).astype(np.float32)


def make_base(base: str, env: Any = None, **settings: Any) -> Any:
    """A fresh base controller for ``env`` (its nominal design, as the exports use)."""
    if base not in BASES:
        raise ValueError(f"base must be one of {list(BASES)}, got {base!r}")
    from agents import agent_class

    return agent_class(base)(env, **settings)
