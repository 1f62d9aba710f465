"""The single env: a batch of one robot, with Gymnasium's ``Env`` interface."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from diffdrive_gym.engine.task import Task
from diffdrive_gym.envs.base import TaskEnvMixin, as_action_array, check_render_mode, check_seed
from diffdrive_gym.simulation.params import RobotParams

_ONE_ROW = np.zeros(1, dtype=np.int64)


class DiffDriveEnv(TaskEnvMixin, gym.Env):
    """One robot on a task (see the registered envs' docstrings for the MDP).

    Args:
        task: the task (a ``Task`` such as ``LineTask``); default: the class's
            ``task_class()`` with ``task_settings`` applied.
        params: the nominal robot, a RobotParams or a dict of its fields (K1, K2 are
            drawn per episode).
        hub_force: "wheel" (default) or "post" (the post's law).
        render_mode: None, "rgb_array" or "human".
        **task_settings: fields of the task (e.g. ``v_ref=1.5``); unknown names raise.
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 20}

    def __init__(self, task: Task | None = None, params: RobotParams | dict | None = None,
                 hub_force: str = "wheel", render_mode: str | None = None,
                 **task_settings: Any) -> None:
        self.render_mode = check_render_mode(render_mode)
        self._make_batch(1, task, params, hub_force, task_settings)
        self.metadata = {**self.metadata, "render_fps": 1.0 / self.task.control_dt}
        self.action_space, self.observation_space = self._single_spaces()

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Start an episode: the observation (float32 (n_obs,), or a dict of such arrays for
        a task with observation groups: a goal env) and the info dict.

        ``seed`` seeds the env's generator (``np_random``); ``options`` are the task's
        reset options (e.g. ``{"motor_constants": (1.0, 0.99), "initial_pose": (x, y,
        theta)}``); unknown keys or bad values raise ValueError.
        """
        checked = self.task.check_options(options)
        super().reset(seed=check_seed("seed", seed))
        self.batch.reset_row(0, self.np_random, checked)
        self.batch.observe(_ONE_ROW)
        self._forget_trails(0)
        if self.render_mode == "human":
            self.render()
        return self._observation(0), self.batch.infos(0)

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Apply ``action`` (2,) in [-1, 1] (clipped; the voltages over ``v_max``) for one
        ``control_dt``: observation (as :meth:`reset`'s), reward, terminated, truncated (always
        False here: the registration's ``TimeLimit`` truncates), info."""
        batch = self.batch
        batch.step(as_action_array(action, (2,))[None])
        if self.render_mode == "human":
            self.render()
        return (self._observation(0), float(batch.reward[0]), bool(batch.status[0]), False,
                batch.infos(0))

    def render(self) -> np.ndarray | None:
        """"rgb_array": a uint8 (height, width, 3) frame; "human": draw the window, None."""
        if self.render_mode is None:
            self._warn_no_render_mode()
            return None
        return self._draw(0, self.render_mode)

    def close(self) -> None:
        """Close the renderer (and its window)."""
        self._close_renderers()
