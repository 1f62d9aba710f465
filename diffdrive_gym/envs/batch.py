"""The batch of robots behind both envs: arrays, resets and the compiled step.

``LineTrackingEnv`` is a batch of one; ``LineTrackingVectorEnv`` a batch of ``num_envs``.
Everything that decides what an episode is lives here once, so the two envs cannot drift
apart: sampling the start, applying reset options, stepping, and the ``info`` values.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from diffdrive_gym import core
from diffdrive_gym.codegen import load_kernels
from diffdrive_gym.envs.kernels import ENV_KERNELS
from diffdrive_gym.envs.task import OBSERVATION_NAMES, LineTask
from diffdrive_gym.layout import N_STATES, STATE_NAMES, check_hub_force
from diffdrive_gym.params import RobotParams

RESET_OPTIONS = ("motor_constants", "initial_pose")
_K1, _K2 = 9, 10  # columns of K1, K2 in a parameter row
_PHI_RATES = slice(STATE_NAMES.index("phi1_dot"), STATE_NAMES.index("phi2_dot") + 1)


def _finite_vector(name: str, value: Any, length: int) -> np.ndarray:
    try:
        vector = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        vector = np.full(length + 1, np.nan)
    if vector.shape != (length,) or not np.all(np.isfinite(vector)):
        raise ValueError(f"{name} must be {length} finite numbers, got {value!r}")
    return vector


def check_reset_options(options: Mapping[str, Any] | None) -> dict[str, np.ndarray]:
    """Validated reset options: motor_constants (K1, K2) > 0, initial_pose (x, y, theta)."""
    if options is None:
        return {}
    if not isinstance(options, Mapping):
        raise ValueError(f"options must be a dict, got {type(options).__name__}")
    unknown = sorted(set(options) - set(RESET_OPTIONS))
    if unknown:
        raise ValueError(f"unknown reset option(s) {unknown}; allowed: {list(RESET_OPTIONS)}")
    checked = {}
    if "motor_constants" in options:
        constants = _finite_vector("options['motor_constants']", options["motor_constants"], 2)
        if np.any(constants <= 0):
            raise ValueError(
                f"options['motor_constants'] must be > 0 N m/A, got {options['motor_constants']!r}"
            )
        checked["motor_constants"] = constants
    if "initial_pose" in options:
        checked["initial_pose"] = _finite_vector(
            "options['initial_pose']", options["initial_pose"], 3
        )
    return checked


class RobotBatch:
    """``n`` robots on one task, with one compiled step for all of them.

    Arrays (row j = robot j): states (n, 9), params (n, 11), memory (n, 3) (cross-track
    integral, previous actions), obs (n, 12) float32, reward (n,), status (n,) (0 running,
    1 off the line, 2 heading, 3 non-finite), errors (n, 3) (cross-track m, heading rad,
    speed m/s), elapsed (n,) control steps since the robot's episode began.
    """

    def __init__(self, n: int, task: LineTask, params: RobotParams, hub_force: str) -> None:
        self.n = n
        self.task = task
        self.params_nominal = params
        self.hub_force = check_hub_force(hub_force)
        self.task_array = task.to_array()
        self.states = np.zeros((n, N_STATES))
        self.params = np.tile(params.to_array(), (n, 1))
        self.memory = np.zeros((n, 3))
        self.obs = np.zeros((n, len(OBSERVATION_NAMES)), dtype=np.float32)
        self.reward = np.zeros(n)
        self.status = np.zeros(n, dtype=np.int64)
        self.errors = np.zeros((n, 3))
        self.elapsed = np.zeros(n, dtype=np.int64)  # control steps since each robot's reset
        self.n_substeps = self._substeps_for_range(task.motor_constant_range)
        self._load_kernels()

    def set_task(self, **changes: Any) -> LineTask:
        """Replace task settings (validated); returns the new task."""
        unknown = sorted(set(changes) - {f.name for f in dataclasses.fields(LineTask)})
        if unknown:
            raise ValueError(f"unknown task setting(s) {unknown}")
        task = dataclasses.replace(self.task, **changes)
        if task.control_dt != self.task.control_dt or task.v_max != self.task.v_max:
            raise ValueError("control_dt and v_max are fixed when the env is made")
        self.n_substeps = max(self.n_substeps, self._substeps_for_range(task.motor_constant_range))
        self.task = task
        self.task_array = task.to_array()
        return task

    def _load_kernels(self) -> None:
        self._kernels = load_kernels(self.hub_force, (core.rk4_step, *ENV_KERNELS))

    def __getstate__(self) -> dict:
        state = self.__dict__.copy()
        del state["_kernels"]  # a compiled module: re-loaded (from the disk cache) on unpickling
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._load_kernels()

    def _substeps_for_range(self, motor_constant_range: tuple[float, float]) -> int:
        """Substeps for every (K1, K2) a range can draw: its four corners bound the poles."""
        lo, hi = motor_constant_range
        return self._substeps_for(np.array([(k1, k2) for k1 in (lo, hi) for k2 in (lo, hi)]))

    def _substeps_for(self, motor_constants: np.ndarray) -> int:
        rows = np.tile(self.params_nominal.to_array(), (len(motor_constants), 1))
        rows[:, [_K1, _K2]] = motor_constants
        return core.stable_substeps(rows, self.task.control_dt, self.task.v_max, self.hub_force)

    def sample_start(self, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """Draw (K1, K2) and the start pose (x, y, theta) of one episode from ``rng``."""
        task = self.task
        motor_constants = rng.uniform(*task.motor_constant_range, size=2)
        offset = rng.uniform(-task.start_offset, task.start_offset)
        heading = rng.uniform(-task.start_heading, task.start_heading)
        normal = (-math.sin(task.line_heading), math.cos(task.line_heading))
        pose = np.array([
            task.line_point[0] + offset * normal[0],
            task.line_point[1] + offset * normal[1],
            task.line_heading + heading,
        ])
        return motor_constants, pose

    def reset_row(self, j: int, rng: np.random.Generator, options: dict[str, np.ndarray]) -> None:
        """Start a new episode for robot j: at rest, sampled (or given) K and pose.

        ``options`` must come from :func:`check_reset_options`. The observation is
        computed by :meth:`observe` (once for all reset rows).
        """
        motor_constants, pose = self.sample_start(rng)
        motor_constants = options.get("motor_constants", motor_constants)
        pose = options.get("initial_pose", pose)
        lo, hi = self.task.motor_constant_range
        if np.any((motor_constants < lo) | (motor_constants > hi)):
            self.n_substeps = max(self.n_substeps, self._substeps_for(motor_constants[None]))
        self.params[j, [_K1, _K2]] = motor_constants
        self.states[j] = 0.0
        self.states[j, :3] = pose
        self.memory[j] = 0.0
        self.reward[j] = 0.0
        self.status[j] = 0
        self.elapsed[j] = 0

    def observe(self, rows: np.ndarray) -> None:
        """Recompute errors and observations of ``rows`` (int64 indices) after resets."""
        self._kernels.observe_rows(self.states, self.params, self.memory, self.task_array,
                                   self.obs, self.errors, rows)

    def step(self, actions: np.ndarray) -> None:
        """Advance every robot one control period with ``actions``, float64 C-contiguous
        (n, 2), clipped to [-1, 1]; a non-finite action raises ValueError, nothing moves."""
        if actions.shape != (self.n, 2):
            raise ValueError(f"actions must have shape {(self.n, 2)}, got {actions.shape}")
        code = self._kernels.step_batch(
            self.states, actions, self.params, self.task_array, self.n_substeps,
            self.memory, self.obs, self.reward, self.status, self.errors, self.elapsed,
        )
        if code != 0:
            raise ValueError(f"action must be finite (values in [-1, 1]), got {actions.tolist()}")
