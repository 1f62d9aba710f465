"""Any registered diffdrive-gym env, natively batched, as a stable-baselines3 ``VecEnv``
(SB3 does not take Gymnasium vector envs, see SB3 issue 1608).

A thin layer over the native vector env in Gymnasium's SAME_STEP autoreset mode, which
is SB3's contract: episodes restart in the step that ends them (the returned observation
is the new episode's first one, the last one goes to ``infos[i]["terminal_observation"]``),
``dones = terminated | truncated`` and ``infos[i]["TimeLimit.truncated"]`` marks time
limits. ``VecMonitor`` and ``VecNormalize`` work on top.

>>> from diffdrive_gym.integrations.sb3 import DiffDriveVecEnv
>>> venv = DiffDriveVecEnv(num_envs=64)                       # DiffDriveLine-v0
>>> venv = DiffDriveVecEnv(64, env_id="DiffDriveLine-v0", v_ref=1.5)   # doctest: +SKIP

:class:`CommandHistory` appends the policy's own recent commands to the observations
(:mod:`diffdrive_gym.integrations.command_history`), for any SB3 ``VecEnv`` (RL Zoo's
``vec_env_wrapper``).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode
from stable_baselines3.common.vec_env.base_vec_env import (
    VecEnv,
    VecEnvIndices,
    VecEnvObs,
    VecEnvStepReturn,
    VecEnvWrapper,
)

from diffdrive_gym.envs.vector_env import DiffDriveVectorEnv
from diffdrive_gym.integrations.command_history import CommandBuffer, check_length
from diffdrive_gym.registration import ENV_ID

PURE_METHODS = ("compute_reward", "compute_terminated", "compute_truncated")
"""Methods that are functions of their arguments (a goal env's; SB3's HerReplayBuffer
calls ``env_method("compute_reward", ..., indices=[0])``): called once for any indices."""


class DiffDriveVecEnv(VecEnv):
    """The native vector env of ``env_id`` behind SB3's ``VecEnv`` interface.

    Args:
        num_envs: number of robots.
        env_id: a registered diffdrive-gym id (default ``DiffDriveLine-v0``).
        **env_kwargs: the env's constructor arguments (as for ``gym.make_vec``).

    ``get_attr``, ``set_attr`` and ``env_method`` honour ``indices``: task settings may
    differ per env (``set_attr("motor_constant_range", (0.9, 1.1), indices=[0])``), and
    ``env_method("reset", indices=[...])`` resets only those envs. Infos carry only
    ``terminal_observation``, ``TimeLimit.truncated`` and, for a task with a success
    termination, ``is_success`` at the end of an episode (what SB3's success-rate
    logging reads; building per-env dicts of every key would cost more than the step);
    the native env's infos hold the rest. A goal task's Dict observations come as SB3's
    dict of arrays (``MultiInputPolicy``), and ``env_method("compute_reward", ...)``
    works for HER (``PURE_METHODS``).
    """

    def __init__(self, num_envs: int, env_id: str = ENV_ID, **env_kwargs: Any) -> None:
        venv = gym.make_vec(env_id, num_envs, vectorization_mode="vector_entry_point",
                            autoreset_mode=AutoresetMode.SAME_STEP, **env_kwargs)
        if not isinstance(venv.unwrapped, DiffDriveVectorEnv):
            raise ValueError(f"env_id must be a diffdrive-gym env, got {env_id!r}")
        self.venv: DiffDriveVectorEnv = venv.unwrapped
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
        obs, reward, terminated, truncated, info = self.venv.step(self._actions)
        dones = terminated | truncated
        infos: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
        success = info["final_info"].get("is_success") if dones.any() else None
        for j in np.flatnonzero(dones):
            infos[j]["terminal_observation"] = info["final_obs"][j]
            infos[j]["TimeLimit.truncated"] = bool(truncated[j] and not terminated[j])
            if success is not None:
                infos[j]["is_success"] = bool(success[j])
        return obs, reward.astype(np.float32), dones, infos

    def close(self) -> None:
        self.venv.close()

    def _indices(self, indices: VecEnvIndices) -> list[int]:
        if indices is None:
            return list(range(self.num_envs))
        if isinstance(indices, (int, np.integer)):
            return [int(indices)]
        return [int(j) for j in indices]

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        values = self.venv.get_attr(attr_name)
        return [values[j] for j in self._indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        rows = self._indices(indices)
        if len(rows) == self.num_envs and sorted(rows) == list(range(self.num_envs)):
            setattr(self.venv, attr_name, value)
        elif attr_name in self.venv.task.EPISODE_SETTINGS:
            self.venv.set_task(rows=rows, **{attr_name: value})
        else:
            raise ValueError(f"{attr_name} is shared by the batch: set it for every env "
                             "(indices=None)")

    def env_method(self, method_name: str, *method_args: Any, indices: VecEnvIndices = None,
                   **method_kwargs: Any) -> list[Any]:
        rows = self._indices(indices)
        if method_name == "reset":
            mask = np.zeros(self.num_envs, dtype=bool)
            mask[rows] = True
            options = {**(method_kwargs.pop("options", None) or {}), "reset_mask": mask}
            obs, _ = self.venv.reset(*method_args, options=options, **method_kwargs)
            return [obs[j] for j in rows]
        if method_name == "set_task":
            self.venv.set_task(rows, *method_args, **method_kwargs)
            return [None for _ in rows]
        if len(rows) != self.num_envs and method_name not in PURE_METHODS:
            raise ValueError(f"{method_name} acts on the whole batch: pass indices=None "
                             f"(per-env methods: reset, set_task; pure: {PURE_METHODS})")
        result = getattr(self.venv, method_name)(*method_args, **method_kwargs)
        return [result for _ in rows]

    def env_is_wrapped(self, wrapper_class: type, indices: VecEnvIndices = None) -> list[bool]:
        return [False for _ in self._indices(indices)]

    def get_images(self) -> Sequence[np.ndarray | None]:
        frames = self.venv.render()
        return list(frames) if frames is not None else [None] * self.num_envs


def appended_observation_space(venv: VecEnv, n_extra: int, wrapper: str) -> gym.spaces.Box:
    """``venv``'s flat Box observation space with ``n_extra`` components in [-1, 1]
    appended (float32), for a wrapper that appends them to a robot's (2,)-action
    observations; ValueError naming ``wrapper`` for any other space."""
    space = venv.observation_space
    if not (isinstance(space, gym.spaces.Box) and len(space.shape) == 1):
        raise ValueError(f"{wrapper} needs a flat Box observation, got {space}")
    if venv.action_space.shape != (2,):
        raise ValueError(f"{wrapper} needs a (2,) action, got {venv.action_space}")
    ones = np.ones(n_extra, dtype=np.float32)
    return gym.spaces.Box(np.concatenate([space.low.astype(np.float32), -ones]),
                          np.concatenate([space.high.astype(np.float32), ones]),
                          dtype=np.float32)


class CommandHistory(VecEnvWrapper):
    """Each observation followed by the last ``length`` commands before the previous one.

    The policy input of :mod:`diffdrive_gym.integrations.command_history`: obs (n_obs,) then
    a_{t-2}, ..., a_{t-1-length} (newest first, clipped to [-1, 1]), zeros at the start
    of every episode (after ``reset``, an autoreset, or ``env_method("reset")``); the
    ``terminal_observation`` of an ending episode carries that episode's commands.
    ``env_method`` returns what the wrapped env returns, as for every SB3 wrapper.
    Observation space: the wrapped Box with ``2 * length`` components in [-1, 1]
    appended. Put it under ``VecNormalize`` (RL Zoo's ``vec_env_wrapper`` does).

    Args:
        venv: an SB3 ``VecEnv`` with a flat Box observation and a (2,) action.
        length: L, 1 to ``command_history.MAX_LENGTH``.
    """

    def __init__(self, venv: VecEnv, length: int = 3) -> None:
        length = check_length("length", length)
        super().__init__(venv, observation_space=appended_observation_space(
            venv, 2 * length, "CommandHistory"))
        self.length = length
        self._buffer = CommandBuffer(venv.num_envs, length)
        self._actions: np.ndarray | None = None

    def reset(self) -> VecEnvObs:
        obs = self.venv.reset()
        self._buffer.clear()
        return self._buffer.extend(obs)

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions)
        self.venv.step_async(actions)

    def step_wait(self) -> VecEnvStepReturn:
        obs, reward, dones, infos = self.venv.step_wait()
        self._buffer.push(self._actions)
        older = self._buffer.older()
        for j in np.flatnonzero(dones):
            if "terminal_observation" in infos[j]:
                infos[j]["terminal_observation"] = np.concatenate(
                    [np.asarray(infos[j]["terminal_observation"], dtype=np.float32),
                     older[j]])
        self._buffer.clear(np.asarray(dones, dtype=bool))
        return self._buffer.extend(obs), reward, dones, infos

    def env_method(self, method_name: str, *method_args: Any, indices: VecEnvIndices = None,
                   **method_kwargs: Any) -> list[Any]:
        result = self.venv.env_method(method_name, *method_args, indices=indices,
                                      **method_kwargs)
        if method_name == "reset":  # those episodes start again: forget their commands
            self._buffer.clear(list(self._get_indices(indices)))
        return result
