"""What the single env and the vector env share: the task, its settings as attributes,
spaces, names and drawing. Both hold a :class:`~diffdrive_gym.engine.batch.RobotBatch`
(of one robot, or of ``num_envs``), made from the same task object."""

from __future__ import annotations

import dataclasses
import inspect
from collections.abc import Mapping
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from diffdrive_gym.engine.batch import RobotBatch
from diffdrive_gym.engine.slots import ERR_CROSS_TRACK, ERR_SPEED
from diffdrive_gym.engine.terms import OBSERVATION_BOUND
from diffdrive_gym.simulation.layout import S_PHI1, S_PHI2, S_THETA, S_X, S_Y
from diffdrive_gym.simulation.params import RobotParams
from diffdrive_gym.tasks.tracking.task import TrackingTask

RENDER_MODES = ("human", "rgb_array")


def check_render_mode(render_mode: str | None) -> str | None:
    """``render_mode`` if it is None or in ``RENDER_MODES``, else a ValueError."""
    if render_mode is not None and render_mode not in RENDER_MODES:
        raise ValueError(f"render_mode must be None or one of {list(RENDER_MODES)}, "
                         f"got {render_mode!r}")
    return render_mode


def make_task(task_class: type[TrackingTask] | None, task: TrackingTask | None,
              settings: Mapping[str, Any]) -> TrackingTask:
    """``task`` (with ``settings`` applied) or ``task_class(**settings)``; unknown setting
    names raise a ValueError listing the allowed ones."""
    if task is None:
        if task_class is None:
            raise ValueError("task must be given (a task such as LineTask), or use a task's "
                             "env class (e.g. DiffDriveLineEnv)")
        task_class.check_names(settings)
        return task_class(**settings)
    if not isinstance(task, TrackingTask):
        raise ValueError(f"task must be a TrackingTask such as LineTask, got {task!r}")
    return task.replace(**settings) if settings else task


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


class TaskEnvMixin:
    """The task behind an env, its settings and names, and drawing a robot.

    Every setting in ``task.EPISODE_SETTINGS`` is an attribute (``env.motor_constant_range
    = (0.9, 1.1)``, or Gymnasium's ``set_attr`` / ``set_wrapper_attr``, SB3's
    ``set_attr``); it applies from the next episode on (limits, speeds and weights from
    the next step).
    """

    task_class: ClassVar[type[TrackingTask] | None] = None
    """The task made when none is given (the tasks' env classes set it)."""
    batch: RobotBatch
    _renderers: list[Any] | tuple = ()  # until made: close() after a failed __init__ works

    def _make_batch(self, n: int, task: TrackingTask | None, params: Any, hub_force: str,
                    settings: Mapping[str, Any]) -> None:
        task = make_task(self.task_class, task, settings)
        self.batch = RobotBatch(n, task, RobotParams.coerce(params), hub_force)
        self._renderers: list[Any] = []

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        for name in (cls.task_class.EPISODE_SETTINGS if cls.task_class else ()):
            if name not in cls.__dict__:
                setattr(cls, name, property(
                    lambda self, name=name: getattr(self.batch.task, name),
                    lambda self, value, name=name: self.set_task(**{name: value}),
                    doc=f"The task's ``{name}`` (settable between episodes)."))

    @classmethod
    def constructor_keywords(cls) -> tuple[str, ...]:
        """Every keyword the constructor takes: its own arguments, then the fields of
        ``task_class`` (passed through ``**task_settings``)."""
        own = [p.name for p in inspect.signature(cls.__init__).parameters.values()
               if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY) and p.name != "self"]
        return (*own, *(f.name for f in dataclasses.fields(cls.task_class)))

    @property
    def task(self) -> TrackingTask:
        """The task (a frozen dataclass); change it with :meth:`set_task`."""
        return self.batch.task

    def set_task(self, **changes: Any) -> None:
        """Change task settings named in ``task.EPISODE_SETTINGS`` (validated)."""
        self.batch.set_task(**changes)

    @property
    def params(self) -> RobotParams:
        """The nominal robot (K1, K2 are drawn per episode)."""
        return self.batch.params_nominal

    @property
    def hub_force(self) -> str:
        """The hub-force law, "wheel" (tau / r) or "post" (the post's r * tau)."""
        return self.batch.hub_force

    @property
    def observation_names(self) -> tuple[str, ...]:
        """The name of each observation component (the task's observation terms)."""
        return self.batch.kernels.observation_names

    @property
    def reward_names(self) -> tuple[str, ...]:
        """The reward terms; ``info["reward_<name>"]`` holds each one's value."""
        return self.batch.kernels.reward_names

    @property
    def termination_reasons(self) -> tuple[str, ...]:
        """Names of the ``info["termination_reason"]`` codes (0: "none")."""
        return self.batch.kernels.termination_reasons

    def _single_spaces(self) -> tuple[spaces.Box, spaces.Box]:
        n_obs = len(self.observation_names)
        return (spaces.Box(-1.0, 1.0, (2,), np.float32),
                spaces.Box(-OBSERVATION_BOUND, OBSERVATION_BOUND, (n_obs,), np.float32))

    def _renderer(self, j: int, mode: str) -> Any:
        from diffdrive_gym.render import Renderer

        while len(self._renderers) <= j:
            self._renderers.append(Renderer(mode, self.metadata["render_fps"]))
        return self._renderers[j]

    def _draw(self, j: int, mode: str) -> np.ndarray | None:
        """Draw robot j with its renderer (see ``diffdrive_gym.render``)."""
        batch = self.batch
        state = batch.states[j]
        params = batch.params_nominal
        return self._renderer(j, mode).draw(
            pose=state[[S_X, S_Y, S_THETA]], wheel_angles=state[[S_PHI1, S_PHI2]],
            half_width=params.w, wheel_radius=params.r,
            cross_track_error=float(batch.errors[j, ERR_CROSS_TRACK]),
            speed=float(batch.errors[j, ERR_SPEED]),
            time=batch.elapsed[j] * batch.task.control_dt, wheel_thickness=params.t_w,
            **batch.task.drawing(batch.geometry[j]),
        )

    def _forget_trails(self, rows: Any) -> None:
        for j in np.atleast_1d(rows):
            if j < len(self._renderers):
                self._renderers[j].reset()

    def _close_renderers(self) -> None:
        for renderer in self._renderers:
            renderer.close()
        self._renderers = []

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state["_renderers"] = []  # pygame objects; new renderers open on the next render()
        return state

    def _warn_no_render_mode(self) -> None:
        gym.logger.warn("render() called without a render_mode; pass render_mode='rgb_array' "
                        "or 'human' when making the env")
