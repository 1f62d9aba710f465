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
from diffdrive_gym.engine.task import Task
from diffdrive_gym.engine.terms import OBSERVATION_BOUND
from diffdrive_gym.simulation.layout import S_PHI1, S_PHI2, S_THETA, S_X, S_Y
from diffdrive_gym.simulation.params import RobotParams

RENDER_MODES = ("human", "rgb_array")


def check_render_mode(render_mode: str | None) -> str | None:
    """``render_mode`` if it is None or in ``RENDER_MODES``, else a ValueError."""
    if render_mode is not None and render_mode not in RENDER_MODES:
        raise ValueError(f"render_mode must be None or one of {list(RENDER_MODES)}, "
                         f"got {render_mode!r}")
    return render_mode


def make_task(task_class: type[Task] | None, task: Task | None,
              settings: Mapping[str, Any]) -> Task:
    """``task`` (with ``settings`` applied) or ``task_class(**settings)``; unknown setting
    names raise a ValueError listing the allowed ones."""
    if task is None:
        if task_class is None:
            raise ValueError("task must be given (a task such as LineTask), or use a task's "
                             "env class (e.g. DiffDriveLineEnv)")
        task_class.check_names(settings)
        return task_class(**settings)
    if not isinstance(task, Task):
        raise ValueError(f"task must be a Task such as LineTask, got {task!r}")
    return task.replace(**settings) if settings else task


def check_seed(name: str, seed: Any) -> int | None:
    """``seed`` as an int if it is None or an integer >= 0 (bool excluded), else a
    ValueError naming ``name`` (Gymnasium takes Python ints only)."""
    if seed is None:
        return None
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"{name} must be None or an integer >= 0, got {seed!r}")
    return int(seed)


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
    ``set_attr``), those of ``task_class`` as properties, more of a given task (one with
    added terms) through ``__getattr__`` / ``__setattr__``; it applies from the next
    episode on (limits, speeds and weights from the next step).
    """

    task_class: ClassVar[type[Task] | None] = None
    """The task made when none is given (the tasks' env classes set it)."""
    batch: RobotBatch
    _renderers: list[Any] | tuple = ()  # until made: close() after a failed __init__ works

    def _make_batch(self, n: int, task: Task | None, params: Any, hub_force: str,
                    settings: Mapping[str, Any]) -> None:
        task = make_task(self.task_class, task, settings)
        self.batch = RobotBatch(n, task, RobotParams.coerce(params), hub_force)
        self._renderers: list[Any] = []
        self._groups = task.observation_groups()

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        for name in (cls.task_class.EPISODE_SETTINGS if cls.task_class else ()):
            if name not in cls.__dict__:
                setattr(cls, name, property(
                    lambda self, name=name: getattr(self.batch.task, name),
                    lambda self, value, name=name: self.set_task(**{name: value}),
                    doc=f"The task's ``{name}`` (settable between episodes)."))

    def __getattr__(self, name: str) -> Any:
        """A setting of the env's task that may change between episodes, also for a task
        with more settings than ``task_class`` (e.g. a term added to it)."""
        batch = self.__dict__.get("batch")
        if batch is not None and name in batch.task.EPISODE_SETTINGS:
            return getattr(batch.task, name)
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")

    def __setattr__(self, name: str, value: Any) -> None:
        batch = self.__dict__.get("batch")
        if batch is not None and name in batch.task.EPISODE_SETTINGS \
                and not isinstance(getattr(type(self), name, None), property):
            self.set_task(**{name: value})
            return
        super().__setattr__(name, value)

    @classmethod
    def constructor_keywords(cls) -> tuple[str, ...]:
        """Every keyword the constructor takes: its own arguments, then the fields of
        ``task_class`` (passed through ``**task_settings``)."""
        own = [p.name for p in inspect.signature(cls.__init__).parameters.values()
               if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY) and p.name != "self"]
        return (*own, *(f.name for f in dataclasses.fields(cls.task_class)))

    @property
    def task(self) -> Task:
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

    def _single_spaces(self) -> tuple[spaces.Box, spaces.Space]:
        """The action space and one robot's observation space: a Box, or for a task with
        observation groups (a goal task) a Dict of Boxes, one per group."""
        action = spaces.Box(-1.0, 1.0, (2,), np.float32)
        if self._groups is None:
            n_obs = len(self.observation_names)
            return action, spaces.Box(-OBSERVATION_BOUND, OBSERVATION_BOUND, (n_obs,),
                                      np.float32)
        return action, spaces.Dict({
            key: spaces.Box(-OBSERVATION_BOUND, OBSERVATION_BOUND, (part.stop - part.start,),
                            np.float32)
            for key, part in self._groups.items()})

    def _observation(self, rows: int | slice) -> np.ndarray | dict[str, np.ndarray]:
        """A copy of the observation of robot ``rows`` (an int) or of a slice of robots: the
        row(s), or a dict of each group's columns."""
        obs = self.batch.obs
        if self._groups is None:
            return obs[rows].copy()
        return {key: obs[rows, part].copy() for key, part in self._groups.items()}

    def _renderer(self, j: int, mode: str) -> Any:
        from diffdrive_gym.render import Renderer

        while len(self._renderers) <= j:
            self._renderers.append(Renderer(mode, self.metadata["render_fps"]))
        return self._renderers[j]

    def _draw(self, j: int, mode: str) -> np.ndarray | None:
        """Draw robot j with its renderer: the task's shapes and readout (see
        ``diffdrive_gym.render``)."""
        batch = self.batch
        state = batch.states[j]
        params = batch.params_nominal
        task = batch.tasks[j]
        return self._renderer(j, mode).draw(
            pose=state[[S_X, S_Y, S_THETA]], wheel_angles=state[[S_PHI1, S_PHI2]],
            shapes=task.shapes(batch.geometry[j]), half_width=params.w,
            wheel_radius=params.r, readout=task.readout(batch.quantities[j]),
            time=batch.elapsed[j] * task.control_dt, wheel_thickness=params.t_w,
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
