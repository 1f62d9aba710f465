"""``DiffDriveLine-v0``: drive the post's robot along a straight line with mismatched motors."""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from diffdrive_gym.envs.batch import RobotBatch, check_reset_options
from diffdrive_gym.envs.task import (
    OBSERVATION_BOUND,
    OBSERVATION_NAMES,
    TERMINATION_REASONS,
    LineTask,
)
from diffdrive_gym.params import RobotParams

_ONE_ROW = np.zeros(1, dtype=np.int64)


def observation_space() -> spaces.Box:
    """Box(-10, 10, (12,), float32), components named by ``OBSERVATION_NAMES``."""
    n = len(OBSERVATION_NAMES)
    return spaces.Box(-OBSERVATION_BOUND, OBSERVATION_BOUND, (n,), np.float32)


def action_space() -> spaces.Box:
    """Box(-1, 1, (2,), float32): the two motor voltages as fractions of v_max."""
    return spaces.Box(-1.0, 1.0, (2,), np.float32)


def check_render_mode(render_mode: str | None, allowed: list[str]) -> str | None:
    """``render_mode`` if it is None or in ``allowed``, else a ValueError listing them."""
    if render_mode is not None and render_mode not in allowed:
        raise ValueError(f"render_mode must be None or one of {allowed}, got {render_mode!r}")
    return render_mode


def as_action_array(action: Any, shape: tuple[int, ...]) -> np.ndarray:
    """``action`` as C-contiguous float64 of ``shape``, or a ValueError naming the form."""
    try:
        array = np.ascontiguousarray(action, dtype=np.float64)
    except (TypeError, ValueError) as error:
        raise ValueError(f"action must be numbers of shape {shape} in [-1, 1], got {action!r}") \
            from error
    if array.shape != shape:
        raise ValueError(f"action must have shape {shape} (values in [-1, 1]), got {array.shape}")
    return array


class LineTrackingEnv(gym.Env[np.ndarray, np.ndarray]):
    """The post's differential-drive robot, asked to follow a straight line at a set speed.

    The two motors' constants K1, K2 differ per episode (the post's point: a 1 % weaker
    motor drifts about 2.5 m in 10 s open loop), and they are hidden from the policy.

    ## Action space
    ``Box(-1, 1, (2,), float32)``: motor voltages V_i = a_i * ``v_max`` (24 V). Actions
    outside [-1, 1] are clipped; a non-finite action or a wrong shape raises ValueError
    (the env is unchanged and keeps working).

    ## Observation space
    ``Box(-10, 10, (12,), float32)``, each component clipped to +-10 (normal driving stays
    within about +-2); only what a real robot senses or computes:

    | index | observation | unit / scale |
    |-------|-------------|--------------|
    | 0 | cross-track error e (left of the line > 0) | e / 0.5 m |
    | 1, 2 | sin, cos of the heading error psi | - |
    | 3 | forward speed error (v - v_ref) / v_ref | - |
    | 4 | yaw rate theta' | 1 rad/s |
    | 5, 6 | wheel rates phi1', phi2' (encoders) | v_ref / r |
    | 7, 8 | motor currents i1, i2 | 100 A |
    | 9, 10 | previous (clipped) action | - |
    | 11 | integral of e dt kept by the env, anti-windup at +-2 m s | 1 m s |

    ## Reward
    With r_track = exp(-|e| / 0.05 m), r_heading = (1 + cos psi) / 2,
    r_speed = exp(-((v - v_ref) / (0.25 v_ref))^2) and effort = (a1^2 + a2^2) / 2:

        reward = r_speed * (0.7 r_track + 0.3 r_heading) * (1 - 0.1 effort)   in [0, 1]

    The speed factor multiplies everything, so parking on the line (v = 0: r_speed =
    exp(-16)) or backing up scores about 0 while tracking at v_ref scores about 1; rewards
    are never negative, so ending an episode early never pays.

    ## Starting state
    At rest, K1 and K2 independently uniform in ``motor_constant_range`` (0.95, 1.05),
    offset across the line uniform in +-``start_offset`` (0.5 m), heading error uniform in
    +-``start_heading`` (0.3 rad). ``reset(options=...)`` overrides with
    ``"motor_constants": (K1, K2)`` and ``"initial_pose": (x, y, theta)``; unknown keys or
    invalid values raise ValueError.

    ## Episode end
    Terminated when |e| > ``max_cross_track`` (2 m), |psi| > ``max_heading_error``
    (pi / 2) or the state is not finite (the state is then held at its last finite value,
    so observations stay finite); ``info["termination_reason"]`` says which. Truncated
    after 400 steps (20 s) by the registration's ``max_episode_steps``.

    ## Info
    On reset and every step: ``"pose"`` (x, y, theta) m, rad; ``"cross_track_error"`` m;
    ``"heading_error"`` rad; ``"speed"`` m/s; ``"motor_constants"`` (K1, K2);
    ``"termination_reason"`` ("" while running).

    ## Arguments
    ``params`` (RobotParams or dict of its fields; K1, K2 are drawn per episode),
    ``hub_force`` ("wheel" or "seed"), ``control_dt`` (0.05 s), ``v_max`` (24 V),
    ``v_ref`` (2 m/s), ``line_point`` ((0, 0) m), ``line_heading`` (0 rad: along +x),
    ``motor_constant_range``, ``start_offset``, ``start_heading``, ``max_cross_track``,
    ``max_heading_error``, ``render_mode`` (None, "rgb_array" or "human").
    The RK4 substeps per control step are chosen from the model's fastest pole over the
    parameters in use (margin 2); see ``diffdrive_gym.core.stable_substeps``. A reset
    with motor constants outside ``motor_constant_range`` can raise that count (it never
    falls again), so later episodes are integrated with the finer step.
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 20}

    def __init__(
        self,
        params: RobotParams | dict | None = None,
        hub_force: str = "wheel",
        control_dt: float = 0.05,
        v_max: float = 24.0,
        v_ref: float = 2.0,
        line_point: tuple[float, float] = (0.0, 0.0),
        line_heading: float = 0.0,
        motor_constant_range: tuple[float, float] = (0.95, 1.05),
        start_offset: float = 0.5,
        start_heading: float = 0.3,
        max_cross_track: float = 2.0,
        max_heading_error: float = math.pi / 2,
        render_mode: str | None = None,
    ) -> None:
        task = LineTask(control_dt, v_max, v_ref, line_point, line_heading,
                        motor_constant_range, start_offset, start_heading, max_cross_track,
                        max_heading_error)
        self.render_mode = check_render_mode(render_mode, self.metadata["render_modes"])
        self.batch = RobotBatch(1, task, RobotParams.coerce(params), hub_force)
        self.task = task
        self.metadata = {**self.metadata, "render_fps": 1.0 / task.control_dt}
        self.action_space = action_space()
        self.observation_space = observation_space()
        self._renderer = None

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        checked = check_reset_options(options)
        super().reset(seed=seed)
        self.batch.reset_row(0, self.np_random, checked)
        self.batch.observe(_ONE_ROW)
        if self._renderer is not None:
            self._renderer.reset()
        if self.render_mode == "human":
            self.render()
        return self.batch.obs[0].copy(), self._info()

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        self.batch.step(as_action_array(action, (2,))[None])
        batch = self.batch
        if self.render_mode == "human":
            self.render()
        return (batch.obs[0].copy(), float(batch.reward[0]), bool(batch.status[0]), False,
                self._info())

    def _info(self) -> dict[str, Any]:
        batch = self.batch
        errors = batch.errors[0]
        return {
            "pose": batch.states[0, :3].copy(),
            "cross_track_error": float(errors[0]),
            "heading_error": float(errors[1]),
            "speed": float(errors[2]),
            "motor_constants": batch.params[0, 9:11].copy(),
            "termination_reason": TERMINATION_REASONS[batch.status[0]],
        }

    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            gym.logger.warn(
                "render() called without a render_mode; pass render_mode='rgb_array' or "
                "'human' to gym.make"
            )
            return None
        if self._renderer is None:
            from diffdrive_gym.render import Renderer

            self._renderer = Renderer(self.render_mode, self.metadata["render_fps"])
        return draw_robot(self._renderer, self.batch, 0)

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state["_renderer"] = None  # pygame objects; a new renderer opens on the next render()
        return state

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None


def draw_robot(renderer: Any, batch: RobotBatch, j: int) -> np.ndarray | None:
    """Draw robot j of ``batch`` with ``renderer`` (see ``diffdrive_gym.render``)."""
    state = batch.states[j]
    params = batch.params_nominal
    return renderer.draw(
        pose=state[:3], wheel_angles=state[3:5], line_point=batch.task.line_point,
        line_heading=batch.task.line_heading, half_width=params.w, wheel_radius=params.r,
        cross_track_error=float(batch.errors[j, 0]), speed=float(batch.errors[j, 2]),
        time=batch.elapsed[j] * batch.task.control_dt, wheel_thickness=params.t_w,
    )
