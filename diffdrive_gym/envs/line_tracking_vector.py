"""The natively batched ``DiffDriveLine-v0``: one compiled call steps every robot."""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from diffdrive_gym.envs.batch import RobotBatch, check_reset_options
from diffdrive_gym.envs.line_tracking import (
    LineTrackingEnv,
    action_space,
    as_action_array,
    check_render_mode,
    draw_robot,
    observation_space,
)
from diffdrive_gym.envs.task import TERMINATION_REASONS, LineTask
from diffdrive_gym.params import RobotParams

_REASONS = np.array(TERMINATION_REASONS)


class LineTrackingVectorEnv(VectorEnv):
    """``num_envs`` copies of :class:`LineTrackingEnv` stepped together.

    Same MDP, arguments and info keys as the single env (info values are arrays with a
    leading ``num_envs`` axis), plus ``max_episode_steps`` (400): the vector env truncates
    by itself (``truncated`` is set at the limit even when the episode also terminated
    on that step, as ``TimeLimit`` does). Autoreset follows Gymnasium 1.x's NEXT_STEP
    mode: the step after an episode ends returns the new episode's first observation
    with reward 0 and terminated = truncated = False, ignoring that env's action.
    ``reset(options=...)`` takes one dict for every env or a list of ``num_envs`` dicts.

    Seeding: ``reset(seed=s)`` gives env i the generator of ``LineTrackingEnv.reset(seed=s
    + i)`` (a list of seeds is also accepted), so env i reproduces a single env seeded
    s + i step for step. ``render()`` draws env 0.
    """

    metadata = {
        "render_modes": ["rgb_array", "human"],
        "render_fps": 20,
        "autoreset_mode": AutoresetMode.NEXT_STEP,
    }

    def __init__(
        self,
        num_envs: int,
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
        max_episode_steps: int = 400,
        render_mode: str | None = None,
    ) -> None:
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) \
                or num_envs < 1:
            raise ValueError(f"num_envs must be an integer >= 1, got {num_envs!r}")
        if isinstance(max_episode_steps, bool) or not isinstance(max_episode_steps,
                                                                 (int, np.integer)) \
                or max_episode_steps < 1:
            raise ValueError(
                f"max_episode_steps must be an integer >= 1, got {max_episode_steps!r}"
            )
        self.render_mode = check_render_mode(render_mode, self.metadata["render_modes"])
        task = LineTask(control_dt, v_max, v_ref, line_point, line_heading,
                        motor_constant_range, start_offset, start_heading, max_cross_track,
                        max_heading_error)
        self.num_envs = int(num_envs)
        self.max_episode_steps = int(max_episode_steps)
        self.task = task
        self.batch = RobotBatch(self.num_envs, task, RobotParams.coerce(params), hub_force)
        self.metadata = {**self.metadata, "render_fps": 1.0 / task.control_dt}
        self.single_action_space = action_space()
        self.single_observation_space = observation_space()
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self._rngs = [seeding.np_random()[0] for _ in range(self.num_envs)]
        self._needs_reset = np.zeros(self.num_envs, dtype=bool)
        self._all_rows = np.arange(self.num_envs, dtype=np.int64)
        self._renderer = None

    def reset(
        self, *, seed: int | list[int] | None = None,
        options: dict[str, Any] | list[dict[str, Any]] | None = None,
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset every env. ``options``: one dict for all envs, or a list of num_envs."""
        if isinstance(options, (list, tuple)):
            if len(options) != self.num_envs:
                raise ValueError(
                    f"options must be a dict or a list of {self.num_envs} dicts, "
                    f"got a list of {len(options)}"
                )
            checked = [check_reset_options(o) for o in options]
        else:
            checked = [check_reset_options(options)] * self.num_envs
        if seed is not None:
            seeds = list(seed) if isinstance(seed, (list, tuple)) else \
                [int(seed) + i for i in range(self.num_envs)]
            if len(seeds) != self.num_envs:
                raise ValueError(f"seed must be an int or {self.num_envs} ints, got {seed!r}")
            self._rngs = [seeding.np_random(s)[0] for s in seeds]
            self._np_random, self._np_random_seed = self._rngs[0], seeds[0]
        for j in range(self.num_envs):
            self.batch.reset_row(j, self._rngs[j], checked[j])
        self.batch.observe(self._all_rows)
        self._needs_reset[:] = False
        if self._renderer is not None:
            self._renderer.reset()
        return self.batch.obs.copy(), self._infos()

    def step(
        self, actions: Any
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        reward, terminated, truncated = self.advance(actions)
        return self.batch.obs.copy(), reward, terminated, truncated, self._infos()

    def advance(self, actions: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`step` without the infos: (reward, terminated, truncated); the new
        observations are in ``self.batch.obs`` (for the SB3 adapter, which has its own)."""
        batch = self.batch
        batch.step(as_action_array(actions, (self.num_envs, 2)))
        terminated = batch.status != 0
        truncated = batch.elapsed >= self.max_episode_steps  # as TimeLimit: both may be set
        reward = batch.reward.copy()
        restarting = np.flatnonzero(self._needs_reset)
        if restarting.size:
            self.restart(restarting)
            reward[restarting] = 0.0
            terminated[restarting] = False
            truncated[restarting] = False
        self._needs_reset = terminated | truncated
        return reward, terminated, truncated

    def restart(self, rows: np.ndarray) -> None:
        """Start new episodes now for the envs in ``rows`` (int64 indices), from their own
        generators; their observations are updated in place. NEXT_STEP autoreset calls this
        one step after an episode ends; the SB3 adapter calls it in the same step."""
        rows = np.asarray(rows, dtype=np.int64)
        for j in rows:
            self.batch.reset_row(j, self._rngs[j], {})
        self.batch.observe(rows)
        self._needs_reset[rows] = False
        if self._renderer is not None and 0 in rows:
            self._renderer.reset()

    @property
    def motor_constant_range(self) -> tuple[float, float]:
        """(lo, hi) of the K1, K2 draws; settable between episodes (e.g. a curriculum)."""
        return self.task.motor_constant_range

    @motor_constant_range.setter
    def motor_constant_range(self, bounds: tuple[float, float]) -> None:
        self.set_task(motor_constant_range=bounds)

    def set_task(self, **changes: Any) -> None:
        """Change task settings (``LineTask`` fields); they apply from the next episode on,
        except the line, limits and speeds, which apply from the next step."""
        self.task = self.batch.set_task(**changes)

    def _infos(self) -> dict[str, Any]:
        batch = self.batch
        return {
            "pose": batch.states[:, :3].copy(),
            "cross_track_error": batch.errors[:, 0].copy(),
            "heading_error": batch.errors[:, 1].copy(),
            "speed": batch.errors[:, 2].copy(),
            "motor_constants": batch.params[:, 9:11].copy(),
            "termination_reason": _REASONS[batch.status],
        }

    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode")
            return None
        if self._renderer is None:
            from diffdrive_gym.render import Renderer

            self._renderer = Renderer(self.render_mode, self.metadata["render_fps"])
        return draw_robot(self._renderer, self.batch, 0)

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state["_renderer"] = None  # pygame objects; a new renderer opens on the next render()
        return state

    def close_extras(self, **kwargs: Any) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None


__all__ = ["LineTrackingVectorEnv", "LineTrackingEnv"]
