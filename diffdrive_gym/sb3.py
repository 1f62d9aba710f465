"""The batched env as a stable-baselines3 ``VecEnv`` (SB3 does not take Gymnasium vector
envs, see SB3 issue 1608).

SB3's contract differs from Gymnasium 1.x's vector API: episodes restart in the same step
(the returned observation is the new episode's first one, the last one goes to
``infos[i]["terminal_observation"]``), ``dones = terminated | truncated`` and
``infos[i]["TimeLimit.truncated"]`` marks time limits. ``VecMonitor`` and
``VecNormalize`` work on top.

>>> from diffdrive_gym.sb3 import DiffDriveVecEnv
>>> venv = DiffDriveVecEnv(num_envs=64)          # kwargs as for LineTrackingVectorEnv
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from stable_baselines3.common.vec_env.base_vec_env import (
    VecEnv,
    VecEnvIndices,
    VecEnvObs,
    VecEnvStepReturn,
)

from diffdrive_gym.envs import LineTrackingVectorEnv


class DiffDriveVecEnv(VecEnv):
    """``LineTrackingVectorEnv`` behind SB3's ``VecEnv`` interface.

    Attribute access (``get_attr``, ``set_attr``, ``env_method``) goes to the one batched
    env for every index, e.g. ``set_attr("motor_constant_range", (0.9, 1.1))`` widens
    the mismatch of the next episodes of all envs.
    """

    def __init__(self, num_envs: int, **env_kwargs: Any) -> None:
        self.venv = LineTrackingVectorEnv(num_envs, **env_kwargs)
        self.render_mode = self.venv.render_mode
        super().__init__(num_envs, self.venv.single_observation_space,
                         self.venv.single_action_space)
        self._actions: np.ndarray | None = None

    def reset(self) -> VecEnvObs:
        # SB3's seed() fills every entry (random ones for seed=None); reset(seed=None)
        # keeps each env's generator running.
        seeds = None if any(s is None for s in self._seeds) else list(self._seeds)
        options = [dict(o) for o in self._options] if any(self._options) else None
        obs, _ = self.venv.reset(seed=seeds, options=options)
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = actions

    def step_wait(self) -> VecEnvStepReturn:
        reward, terminated, truncated = self.venv.advance(self._actions)
        obs = self.venv.batch.obs.copy()
        dones = terminated | truncated
        infos: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
        done_rows = np.flatnonzero(dones)
        if done_rows.size:
            for j in done_rows:
                infos[j]["terminal_observation"] = obs[j]
                infos[j]["TimeLimit.truncated"] = bool(truncated[j] and not terminated[j])
            self.venv.restart(done_rows)
            obs = obs.copy()
            obs[done_rows] = self.venv.batch.obs[done_rows]
        return obs, reward.astype(np.float32), dones, infos

    def close(self) -> None:
        self.venv.close()

    def _indices(self, indices: VecEnvIndices) -> Sequence[int]:
        if indices is None:
            return range(self.num_envs)
        if isinstance(indices, (int, np.integer)):
            return [int(indices)]
        return indices

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        value = getattr(self.venv, attr_name)
        return [value for _ in self._indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        if indices is not None and len(self._indices(indices)) != self.num_envs:
            raise ValueError("set_attr acts on the whole batch: pass indices=None")
        setattr(self.venv, attr_name, value)

    def env_method(self, method_name: str, *method_args: Any, indices: VecEnvIndices = None,
                   **method_kwargs: Any) -> list[Any]:
        result = getattr(self.venv, method_name)(*method_args, **method_kwargs)
        return [result for _ in self._indices(indices)]

    def env_is_wrapped(self, wrapper_class: type, indices: VecEnvIndices = None) -> list[bool]:
        return [False for _ in self._indices(indices)]

    def get_images(self) -> Sequence[np.ndarray | None]:
        return [self.venv.render()]
