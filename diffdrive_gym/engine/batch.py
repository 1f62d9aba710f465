"""The batch of robots behind every env: arrays, resets and the compiled step.

A single env is a batch of one, a vector env a batch of ``num_envs``, both made from the
same task object. Everything that decides what an episode is lives here once, so the
envs cannot drift apart: sampling the start, applying reset options, stepping, and the
``info`` values.

The RK4 substep count is fixed when the batch is made, from the worst case of every
parameter the task may draw or be given (``motor_constant_bounds``); it never changes
afterwards, so the same seed and options give the same episode bit for bit whatever
happened before.

Threads: with ``threads`` > 1 (:attr:`RobotBatch.threads`; default from the environment
variable ``DIFFDRIVE_GYM_THREADS``, else 1) a step is split into that many contiguous
blocks of robots, each stepped by the same compiled kernel (which releases the GIL) in
its own thread with its own scratch; robots do not interact, so the result is the
serial step's bit for bit. It pays for large batches on a machine with a core to spare
(N = 1024 on 2 cores: about 1.9x, ``scripts/benchmark.py --only threads``); blocks are
never smaller than ``MIN_THREAD_ROWS`` robots. Leave it at 1 where another process or
library already uses the cores (``scripts/train_ppo.py`` trains on 32 robots with one
torch thread and keeps the step serial).
"""

from __future__ import annotations

import itertools
import os
from collections.abc import Mapping
from concurrent.futures import ThreadPoolExecutor
from typing import Any

import numpy as np

from diffdrive_gym.engine.assemble import q_values, task_kernels
from diffdrive_gym.engine.slots import (
    ERR_CROSS_TRACK,
    ERR_HEADING,
    ERR_PROGRESS,
    ERR_SPEED,
    MEM_DELAY,
    MEM_REFERENCE_INDEX,
    N_ERRORS,
    N_MEMORY,
    SET_NOISE_ON,
)
from diffdrive_gym.engine.step import WORK_LENGTH
from diffdrive_gym.simulation import core
from diffdrive_gym.simulation.layout import (
    N_STATES,
    P_K1,
    P_K2,
    PARAMETER_NAMES,
    S_THETA,
    S_X,
    check_hub_force,
)
from diffdrive_gym.simulation.params import RobotParams
from diffdrive_gym.tasks.tracking.task import TrackingTask
from diffdrive_gym.validation import positive_integer

THREADS_ENV_VAR = "DIFFDRIVE_GYM_THREADS"
"""Environment variable with the default number of threads a batch steps with (1)."""
MIN_THREAD_ROWS = 128
"""The fewest robots a thread steps: below it a thread's hand-off (tens of us) costs
more than it saves."""
_pool: ThreadPoolExecutor | None = None  # shared by every batch; grown on demand
_pool_size = 0

_POSE = slice(S_X, S_THETA + 1)
_K_SLICE = slice(P_K1, P_K2 + 1)  # the motor constants' columns
assert P_K2 == P_K1 + 1


class RobotBatch:
    """``n`` robots on one task, with one compiled step for all of them.

    Arrays (row j = robot j): states (n, 9), params (n, 11), geometry (n, g) the
    reference rows, memory (n, N_MEMORY), obs (n, n_obs) float32, reward (n,),
    reward_terms (n, n_reward_terms) the reward terms' values, status (n,) (0 running,
    else a code named by ``termination_reasons``), errors (n, N_ERRORS), elapsed (n,)
    control steps since the robot's episode began.
    """

    def __init__(self, n: int, task: TrackingTask, params: RobotParams, hub_force: str) -> None:
        if not isinstance(task, TrackingTask):
            raise ValueError(f"task must be a TrackingTask (e.g. LineTask), got {task!r}")
        self.n = n
        self.params_nominal = params
        self.hub_force = check_hub_force(hub_force)
        self.kernels = task_kernels(task, self.hub_force)
        self.tasks = [task] * n
        self.settings = np.tile(task.settings_array(), (n, 1))
        self.q = np.tile(q_values(task, self.kernels.layout), (n, 1))
        self.states = np.zeros((n, N_STATES))
        self.params = np.tile(params.to_array(), (n, 1))
        self.geometry = np.zeros((n, task.reference.geometry_length))
        self.memory = np.zeros((n, N_MEMORY + 2 * task.max_action_delay))
        self.noise = np.zeros(n, dtype=np.uint64)
        self.obs = np.zeros((n, len(self.kernels.observation_names)), dtype=np.float32)
        self.reward = np.zeros(n)
        self.reward_terms = np.zeros((n, len(self.kernels.reward_names)))
        self.status = np.zeros(n, dtype=np.int64)
        self.errors = np.zeros((n, N_ERRORS))
        self.elapsed = np.zeros(n, dtype=np.int64)
        self.n_substeps = self._substeps(task)
        self._all_active = np.ones(n, dtype=np.bool_)
        self.work = np.empty(WORK_LENGTH + self.kernels.module.N_CONSTANTS)
        self._reward_keys = tuple(f"reward_{name}" for name in self.kernels.reward_names)
        self.threads = default_threads()

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        del state["kernels"]  # a compiled module: re-loaded (from the disk cache) on unpickling
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self.kernels = task_kernels(self.task, self.hub_force)

    def _substeps(self, task: TrackingTask) -> int:
        """Substeps for every robot the task may draw or be given: the corners of
        ``motor_constant_bounds`` and ``param_ranges`` bound the poles."""
        ranges = {"K1": task.motor_constant_bounds, "K2": task.motor_constant_bounds,
                  **task.param_ranges}
        columns = [PARAMETER_NAMES.index(name) for name in ranges]
        corners = np.array(list(itertools.product(*ranges.values())))
        rows = np.tile(self.params_nominal.to_array(), (len(corners), 1))
        rows[:, columns] = corners
        return core.stable_substeps(rows, task.control_dt, task.v_max, self.hub_force)

    @property
    def threads(self) -> int:
        """Threads a step runs in (1: serial); the rows are split into contiguous blocks
        of at least ``MIN_THREAD_ROWS``, so small batches step serially."""
        return self._threads

    @threads.setter
    def threads(self, value: int) -> None:
        self._threads = positive_integer("threads", value)
        blocks = max(1, min(self._threads, self.n // MIN_THREAD_ROWS))
        edges = np.linspace(0, self.n, blocks + 1).round().astype(int)
        self._blocks = [(int(a), int(b)) for a, b in zip(edges[:-1], edges[1:], strict=True)]
        self._block_work = [np.empty_like(self.work) for _ in self._blocks[1:]]

    @property
    def task(self) -> TrackingTask:
        """Robot 0's task (every robot's has the same terms and fixed settings)."""
        return self.tasks[0]

    def set_task(self, rows: Any = None, **changes: Any) -> None:
        """Replace task settings that may change between episodes (validated), for the
        robots in ``rows`` (indices; default all)."""
        fixed = sorted(set(changes) - set(self.task.EPISODE_SETTINGS))
        if fixed:
            raise ValueError(f"{fixed} are fixed when the env is made; settings that may "
                             f"change between episodes: {list(self.task.EPISODE_SETTINGS)}")
        rows = np.arange(self.n) if rows is None else np.atleast_1d(rows).astype(np.int64)
        if np.any((rows < 0) | (rows >= self.n)):
            raise ValueError(f"env indices must be in 0..{self.n - 1}, got {rows.tolist()}")
        updated: dict[TrackingTask, TrackingTask] = {}
        for old in {self.tasks[j] for j in rows}:  # rows share a few distinct tasks
            task = old.replace(**changes)
            if task_kernels(task, self.hub_force) is not self.kernels:
                raise ValueError(f"{sorted(changes)} would change the task's terms (e.g. "
                                 "a weight from 0 adds a term); make a new env instead")
            updated[old] = task
        groups: dict[TrackingTask, list[int]] = {}  # every new task validated: now apply
        for j in rows:
            groups.setdefault(updated[self.tasks[j]], []).append(int(j))
        for task, same in groups.items():
            for j in same:
                self.tasks[j] = task
            self.settings[same] = task.settings_array()
            self.q[same] = q_values(task, self.kernels.layout)

    def reset_row(self, j: int, rng: np.random.Generator, options: Mapping[str, Any]) -> None:
        """Start a new episode for robot j: at rest, sampled (or given) K and pose.

        ``options`` must come from ``task.check_options``. The observation is computed by
        :meth:`observe` (once for all reset rows).
        """
        task = self.tasks[j]
        motor_constants = rng.uniform(*task.motor_constant_range, size=2)
        offset = rng.uniform(-task.start_offset, task.start_offset)
        heading = rng.uniform(-task.start_heading, task.start_heading)
        self.geometry[j] = task.new_geometry(rng, options)
        pose = task.start_pose(self.geometry[j], offset, heading)
        self.memory[j] = 0.0
        # Realism draws come last, and only when asked for, so a plain task's episodes
        # use the generator exactly as before.
        delay = task.action_delay
        if isinstance(delay, tuple):
            delay = int(rng.integers(delay[0], delay[1] + 1))
        self.memory[j, MEM_DELAY] = delay
        if self.settings[j, SET_NOISE_ON] > 0.0:
            self.noise[j] = rng.integers(0, 2**63, dtype=np.uint64)
        for name, (lo, hi) in task.param_ranges.items():
            self.params[j, PARAMETER_NAMES.index(name)] = rng.uniform(lo, hi)
        self.params[j, _K_SLICE] = options.get("motor_constants", motor_constants)
        self.states[j] = 0.0
        self.states[j, _POSE] = options.get("initial_pose", pose)
        # a pose placed relative to the reference's start is matched from there; a given
        # one by a search of the whole reference
        self.memory[j, MEM_REFERENCE_INDEX] = -1.0 if "initial_pose" in options else 0.0
        self.reward[j] = 0.0
        self.reward_terms[j] = 0.0
        self.status[j] = 0
        self.elapsed[j] = 0

    def observe(self, rows: np.ndarray) -> None:
        """Recompute errors and observations of ``rows`` (int64 indices) after resets."""
        self.kernels.module.observe_rows(self.states, self.params, self.settings, self.q,
                                         self.geometry, self.memory, self.noise, self.obs,
                                         self.errors, rows)

    def step(self, actions: np.ndarray, active: np.ndarray | None = None) -> None:
        """Advance the ``active`` robots (bool (n,), default all) one control period with
        ``actions``, float64 C-contiguous (n, 2), clipped to [-1, 1]; a non-finite action
        of an active robot raises ValueError and nothing moves. Inactive rows' actions
        are not read."""
        if actions.shape != (self.n, 2):
            raise ValueError(f"actions must have shape {(self.n, 2)}, got {actions.shape}")
        active = self._all_active if active is None else active
        if len(self._blocks) == 1:
            code = self._step_rows(0, self.n, actions, active, self.work)
        else:
            code = self._step_threaded(actions, active)
        if code != 0:
            raise ValueError(f"action must be finite (values in [-1, 1]), got "
                             f"{actions[code - 1].tolist()} for env {code - 1}")

    def _step_rows(self, a: int, b: int, actions: np.ndarray, active: np.ndarray,
                   work: np.ndarray) -> int:
        """The compiled step of robots a..b-1 (views of every array): 0, or 1 + the first
        of them (numbered in the whole batch) whose action is not finite."""
        code = self.kernels.module.step_batch(
            self.states[a:b], actions[a:b], self.params[a:b], self.settings[a:b],
            self.q[a:b], self.geometry[a:b], self.n_substeps, self.memory[a:b],
            self.noise[a:b], self.obs[a:b], self.reward[a:b], self.reward_terms[a:b],
            self.status[a:b], self.errors[a:b], self.elapsed[a:b], active[a:b], work)
        return code + a if code else 0

    def _step_threaded(self, actions: np.ndarray, active: np.ndarray) -> int:
        """Every block in its own thread (the first in this one), after the check the
        serial step makes first: a non-finite action of an active robot moves nothing."""
        bad = np.flatnonzero(active & ~np.isfinite(actions).all(axis=1))
        if bad.size:
            return 1 + int(bad[0])
        global _pool, _pool_size
        if _pool_size < len(self._blocks) - 1:
            _pool_size = len(self._blocks) - 1
            _pool = ThreadPoolExecutor(_pool_size, thread_name_prefix="diffdrive_gym_step")
        others = [_pool.submit(self._step_rows, a, b, actions, active, work)
                  for (a, b), work in zip(self._blocks[1:], self._block_work, strict=True)]
        a, b = self._blocks[0]
        self._step_rows(a, b, actions, active, self.work)
        for future in others:
            future.result()
        return 0

    def infos(self, rows: slice | int) -> dict[str, Any]:
        """The info values of ``rows``: numpy arrays with a leading robot axis for a slice,
        numpy scalars and arrays for one robot (an int)."""
        if isinstance(rows, (int, np.integer)):
            return self._info_of(int(rows))
        errors = self.errors[rows]
        info = {
            "pose": self.states[rows, _POSE].copy(),
            "cross_track_error": errors[:, ERR_CROSS_TRACK].copy(),
            "heading_error": errors[:, ERR_HEADING].copy(),
            "speed": errors[:, ERR_SPEED].copy(),
            "progress": errors[:, ERR_PROGRESS].copy(),
            "motor_constants": self.params[rows, _K_SLICE].copy(),
            "termination_reason": self.status[rows].copy(),
        }
        terms = self.reward_terms[rows]
        for k, key in enumerate(self._reward_keys):
            info[key] = terms[:, k].copy()
        return info

    def _info_of(self, j: int) -> dict[str, Any]:
        errors = self.errors[j]  # indexing a row's entries gives numpy scalars (copies)
        info = {
            "pose": self.states[j, _POSE].copy(),
            "cross_track_error": errors[ERR_CROSS_TRACK],
            "heading_error": errors[ERR_HEADING],
            "speed": errors[ERR_SPEED],
            "progress": errors[ERR_PROGRESS],
            "motor_constants": self.params[j, _K_SLICE].copy(),
            "termination_reason": self.status[j],
        }
        terms = self.reward_terms[j]
        for k, key in enumerate(self._reward_keys):
            info[key] = terms[k]  # a numpy scalar (iterating the row would be 8x slower)
        return info


def default_threads() -> int:
    """The threads a new batch steps with: ``$DIFFDRIVE_GYM_THREADS`` (an integer >= 1),
    else 1."""
    value = os.environ.get(THREADS_ENV_VAR)
    if value is None or value == "":
        return 1
    try:
        return positive_integer(THREADS_ENV_VAR, int(value))
    except ValueError:
        raise ValueError(f"{THREADS_ENV_VAR} must be an integer >= 1, got {value!r}") from None
