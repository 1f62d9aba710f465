"""The batch of robots behind every env: arrays, resets and the compiled step.

A single env is a batch of one, a vector env a batch of ``num_envs``, both made from the
same task object. Everything that decides what an episode is lives here once, so the
envs cannot drift apart: sampling the start, applying reset options, stepping, and the
``info`` values. The task says what is specific to it (its start distribution, geometry,
quantities, memory and terms: :class:`~diffdrive_gym.engine.task.Task`).

The RK4 substep count is fixed when the batch is made, from the worst case of every
parameter the task may draw or be given (``motor_constant_bounds``, ``param_ranges``);
it never changes afterwards, so the same seed and options give the same episode bit for
bit whatever happened before. So are the terms: a reward term whose weight is 0 when
the batch is made and which is optional (``RewardTerm.optional``) is not compiled in,
and asking for it later raises a ValueError that says to make a new env.

Threads: with ``threads`` > 1 (:attr:`RobotBatch.threads`; default from the environment
variable ``DIFFDRIVE_GYM_THREADS``, else 1) a step is split into that many contiguous
blocks of robots, each stepped by the same compiled kernel (which releases the GIL) in
its own thread with its own scratch; robots do not interact, so the result is the
serial step's bit for bit. It can pay only for large batches on a machine with a core
to spare (measured by ``scripts/benchmark.py --only threads``); blocks are
never smaller than ``MIN_THREAD_ROWS`` robots. Leave it at 1 where another process or
library already uses the cores (``scripts/train_ppo.py`` trains on 128 robots, one
block, with torch's threads beside the env: one while it steps, two in the updates).
"""

from __future__ import annotations

import itertools
import os
from collections.abc import Mapping
from concurrent.futures import ThreadPoolExecutor
from typing import Any

import numpy as np

from diffdrive_gym.engine import draws
from diffdrive_gym.engine.assemble import task_kernels, term_settings_values
from diffdrive_gym.engine.slots import MEM_DELAY, SET_NOISE_ON
from diffdrive_gym.engine.step import work_length
from diffdrive_gym.engine.task import Task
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

    Arrays (row j = robot j): states (n, 9), params (n, 11), settings (n, n_settings),
    term_settings (n, n_t), geometry (n, g) the reference or goal rows, memory
    (n, n_memory), obs (n, n_obs) float32, reward (n,), reward_terms (n, n_reward_terms)
    the reward terms' values, status (n,) (0 running, else a code named by
    ``termination_reasons``), quantities (n, n_quantities) the task's true quantities,
    elapsed (n,) control steps since the robot's episode began.
    """

    def __init__(self, n: int, task: Task, params: RobotParams, hub_force: str) -> None:
        if not isinstance(task, Task):
            raise ValueError(f"task must be a Task (e.g. LineTask), got {task!r}")
        self.n = n
        self.params_nominal = params
        self.hub_force = check_hub_force(hub_force)
        self.kernels = task_kernels(task, self.hub_force)
        module = self.kernels.module
        self.tasks = [task] * n
        self.settings = np.tile(task.settings_array(), (n, 1))
        self.term_settings = np.tile(
            term_settings_values(task, self.kernels.term_settings_index), (n, 1))
        self.states = np.zeros((n, N_STATES))
        self.params = np.tile(params.to_array(), (n, 1))
        self.geometry = np.zeros((n, task.geometry.length))
        self.memory = np.zeros((n, module.N_MEMORY + 2 * task.max_action_delay))
        self.noise = np.zeros(n, dtype=np.uint64)
        self.obs = np.zeros((n, len(self.kernels.observation_names)), dtype=np.float32)
        self.reward = np.zeros(n)
        self.reward_terms = np.zeros((n, len(self.kernels.reward_names)))
        self.status = np.zeros(n, dtype=np.int64)
        self.quantities = np.zeros((n, module.N_QUANTITIES))
        self.elapsed = np.zeros(n, dtype=np.int64)
        self.n_substeps = self._substeps(task)
        self._all_active = np.ones(n, dtype=np.bool_)
        self._observed = np.zeros(n, dtype=np.bool_)  # the rows observe() recomputes
        self._no_actions = np.zeros((n, 2))  # what observe() passes the step for actions
        self.work = np.empty(work_length(module.N_QUANTITIES, module.N_CONSTANTS))
        self._reward_keys = tuple(f"reward_{name}" for name in self.kernels.reward_names)
        self._info_slots = tuple((q.name, k) for k, q in enumerate(task.QUANTITIES) if q.info)
        self._success_codes = np.array(self.kernels.success_codes, dtype=np.int64)
        self.threads = default_threads()

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        del state["kernels"]  # a compiled module: re-loaded (from the disk cache) on unpickling
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self.__dict__.setdefault("_observed", np.zeros(self.n, dtype=np.bool_))  # older pickles
        self.__dict__.setdefault("_no_actions", np.zeros((self.n, 2)))
        self.kernels = task_kernels(self.task, self.hub_force)

    def _substeps(self, task: Task) -> int:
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
    def task(self) -> Task:
        """Robot 0's task (every robot's has the same terms and fixed settings)."""
        return self.tasks[0]

    @property
    def has_success(self) -> bool:
        """Whether the task has a "success" termination (``info["is_success"]``)."""
        return len(self._success_codes) > 0

    def set_task(self, rows: Any = None, **changes: Any) -> None:
        """Replace task settings that may change between episodes (validated), for the
        robots in ``rows`` (indices; default all)."""
        fixed = sorted(set(changes) - set(self.task.EPISODE_SETTINGS))
        if fixed:
            self.task.check_names(changes)
            raise ValueError(f"{fixed} are fixed when the env is made; settings that may "
                             f"change between episodes: {list(self.task.EPISODE_SETTINGS)}")
        rows = np.arange(self.n) if rows is None else np.atleast_1d(rows).astype(np.int64)
        if np.any((rows < 0) | (rows >= self.n)):
            raise ValueError(f"env indices must be in 0..{self.n - 1}, got {rows.tolist()}")
        updated: dict[Task, tuple[Task, np.ndarray]] = {}
        for old in {self.tasks[j] for j in rows}:  # rows share a few distinct tasks
            task = old.replace(**changes)
            updated[old] = (task, term_settings_values(task, self.kernels.term_settings_index))
        groups: dict[Task, list[int]] = {}  # every new task validated: now apply
        for j in rows:
            groups.setdefault(updated[self.tasks[j]][0], []).append(int(j))
        rows_of = {new: values for new, values in updated.values()}
        for task, same in groups.items():
            for j in same:
                self.tasks[j] = task
            self.settings[same] = task.settings_array()
            self.term_settings[same] = rows_of[task]

    def reset_row(self, j: int, rng: np.random.Generator, options: Mapping[str, Any]) -> None:
        """Start a new episode for robot j: at rest, sampled (or given) K and start.

        ``options`` must come from ``task.check_options``. The observation is computed by
        :meth:`observe` (once for all reset rows).
        """
        task = self.tasks[j]
        motor_constants = draws.uniform_pair(rng, *task.motor_constant_range)
        self.memory[j] = 0.0
        pose = task.start_episode(rng, options, self.geometry[j], self.memory[j])
        # Realism draws come last, and only when asked for, so a plain task's episodes
        # use the generator exactly as before.
        delay = task.action_delay
        if isinstance(delay, tuple):
            delay = int(rng.integers(delay[0], delay[1] + 1))
        self.memory[j, MEM_DELAY] = delay
        if self.settings[j, SET_NOISE_ON] > 0.0:
            self.noise[j] = rng.integers(0, 2**63, dtype=np.uint64)
        for name, (lo, hi) in task.param_ranges.items():
            self.params[j, PARAMETER_NAMES.index(name)] = draws.uniform(rng, lo, hi)
        self.params[j, _K_SLICE] = options.get("motor_constants", motor_constants)
        self.states[j] = 0.0
        self.states[j, _POSE] = options.get("initial_pose", pose)
        self.reward[j] = 0.0
        self.reward_terms[j] = 0.0
        self.status[j] = 0
        self.elapsed[j] = 0

    def observe(self, rows: np.ndarray) -> None:
        """Recompute quantities and observations of ``rows`` (int64 indices) after resets
        (the step's entry point with ``observe_only``: nothing moves)."""
        observed = self._observed
        observed[:] = False
        observed[rows] = True
        self.kernels.module.step_batch(
            self.states, self._no_actions, self.params, self.settings, self.term_settings,
            self.geometry, self.n_substeps, self.memory, self.noise, self.obs, self.reward,
            self.reward_terms, self.status, self.quantities, self.elapsed, observed,
            self.work, True)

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
            self.term_settings[a:b], self.geometry[a:b], self.n_substeps, self.memory[a:b],
            self.noise[a:b], self.obs[a:b], self.reward[a:b], self.reward_terms[a:b],
            self.status[a:b], self.quantities[a:b], self.elapsed[a:b], active[a:b], work,
            False)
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

    def score(self, quantities: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(reward, status, reward terms) of rows of quantities (m, n_quantities) under
        robot 0's task, with the same compiled terms as the step (a task with
        ``REWARD_FROM_QUANTITIES``)."""
        score = getattr(self.kernels.module, "score_quantities", None)
        if score is None:
            raise ValueError(f"{type(self.task).__name__}'s reward is not a function of its "
                             "quantities alone (REWARD_FROM_QUANTITIES is False)")
        rows = np.ascontiguousarray(quantities, dtype=np.float64)
        reward = np.zeros(len(rows))
        status = np.zeros(len(rows), dtype=np.int64)
        terms = np.zeros((len(rows), len(self.kernels.reward_names)))
        score(rows, self.params[0], self.settings[0], self.term_settings[0], reward, status,
              terms)
        return reward, status, terms

    def infos(self, rows: slice | int) -> dict[str, Any]:
        """The info values of ``rows``: numpy arrays with a leading robot axis for a slice,
        numpy scalars and arrays for one robot (an int)."""
        if isinstance(rows, (int, np.integer)):
            return self._info_of(int(rows))
        quantities = self.quantities[rows]
        info = {"pose": self.states[rows, _POSE].copy()}
        for name, k in self._info_slots:
            info[name] = quantities[:, k].copy()
        info["motor_constants"] = self.params[rows, _K_SLICE].copy()
        info["termination_reason"] = self.status[rows].copy()
        if self.has_success:
            info["is_success"] = np.isin(self.status[rows], self._success_codes)
        terms = self.reward_terms[rows]
        for k, key in enumerate(self._reward_keys):
            info[key] = terms[:, k].copy()
        return info

    def _info_of(self, j: int) -> dict[str, Any]:
        quantities = self.quantities[j]  # indexing a row's entries gives numpy scalars
        info = {"pose": self.states[j, _POSE].copy()}
        for name, k in self._info_slots:
            info[name] = quantities[k]
        info["motor_constants"] = self.params[j, _K_SLICE].copy()
        info["termination_reason"] = self.status[j]
        if self.has_success:
            # a plain bool, as Gymnasium-Robotics' (a vector env of single envs makes bool
            # arrays of it, as the native one does)
            info["is_success"] = bool(self.status[j] in self._success_codes)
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
