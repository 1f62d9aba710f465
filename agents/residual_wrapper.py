"""The SB3 side of residual policy learning (:mod:`agents.residual`): the env a residual
policy trains in, for RL Zoo's ``vec_env_wrapper`` and ``scripts/train_ppo.py``."""

from __future__ import annotations

from typing import Any

import numpy as np
from stable_baselines3.common.vec_env.base_vec_env import (
    VecEnv,
    VecEnvIndices,
    VecEnvObs,
    VecEnvStepReturn,
    VecEnvWrapper,
)

from agents.residual import check_scale, compose, make_base
from diffdrive_gym.integrations.sb3 import appended_observation_space


class Residual(VecEnvWrapper):
    """The env seen by a residual policy: a base controller acts (``base_name``, one of
    :data:`agents.residual.BASES`), the policy adds ``scale`` x r.

    Observations: the wrapped one (n_obs,) followed by the base's command for it (2,), in
    [-1, 1]; ``terminal_observation`` of an ending episode likewise (the base's command
    for the last observation). Actions: the residual r, clipped to [-1, 1]; the env is
    given :func:`~agents.residual.compose` (base, r, scale). One base agent acts on the
    whole batch, with its memory per env (the same actions as one base per env), each
    env's reset at every episode start (``reset``, an autoreset, ``env_method("reset")``,
    which returns what the wrapped env returns, as for every SB3 wrapper). Put it directly
    on the diffdrive-gym ``VecEnv`` (under ``CommandHistory`` and ``VecNormalize``): the
    base reads the env's raw observations. Use a subclass that names its base:
    :class:`LQRResidual` (tracking tasks), :class:`MoveToPoseResidual` (parking, on the
    flat id).

    Args:
        venv: an SB3 ``VecEnv`` of a diffdrive-gym env (``DiffDriveVecEnv``, optionally
            monitored).
        scale: the residual's reach, in (0, ``MAX_SCALE``].
    """

    base_name = "lqr"

    def __init__(self, venv: VecEnv, scale: float = 0.5) -> None:
        self.scale = check_scale("scale", scale)
        super().__init__(venv, observation_space=appended_observation_space(
            venv, 2, type(self).__name__))
        self._base = make_base(self.base_name, venv)
        self._base_actions = np.zeros((venv.num_envs, 2), dtype=np.float32)

    @property
    def metadata_entry(self) -> dict[str, Any]:
        """What ``model.json`` records under ``residual``."""
        return {"base": self.base_name, "scale": self.scale}

    def _with_base(self, obs: np.ndarray) -> np.ndarray:
        self._base_actions = self._base.act(obs)
        return np.concatenate([np.asarray(obs, dtype=np.float32), self._base_actions],
                              axis=1)

    def reset(self) -> VecEnvObs:
        obs = self.venv.reset()
        self._base.reset()
        return self._with_base(obs)

    def step_async(self, actions: np.ndarray) -> None:
        self.venv.step_async(compose(self._base_actions, actions, self.scale))

    def step_wait(self) -> VecEnvStepReturn:
        obs, reward, dones, infos = self.venv.step_wait()
        ended = np.flatnonzero(dones)
        last = [j for j in ended if "terminal_observation" in infos[j]]
        if last:  # the LQR's command for each ending episode's last observation
            observations = np.array([infos[j]["terminal_observation"] for j in last],
                                    dtype=np.float32)
            commands = self._base.act(observations, rows=last)
            for j, observation, command in zip(last, observations, commands, strict=True):
                infos[j]["terminal_observation"] = np.concatenate([observation, command])
        if len(ended):
            self._base.reset(ended)
        return self._with_base(obs), reward, dones, infos

    def env_method(self, method_name: str, *method_args: Any, indices: VecEnvIndices = None,
                   **method_kwargs: Any) -> list[Any]:
        result = self.venv.env_method(method_name, *method_args, indices=indices,
                                      **method_kwargs)
        if method_name == "reset":  # those episodes start again, from the returned obs
            rows = list(self._get_indices(indices))
            if self._base.n_rows is None:
                self._base.start(self.num_envs)
            self._base.reset(rows)
            self._base_actions[rows] = self._base.act(np.array(result), rows=rows)
        return result


class LQRResidual(Residual):
    """:class:`Residual` on the LQR (:class:`agents.lqr.LQRAgent`), for the tracking tasks."""

    base_name = "lqr"


class MoveToPoseResidual(Residual):
    """:class:`Residual` on the posture controller
    (:class:`agents.move_to_pose.MoveToPoseAgent`), for ``DiffDriveParkingFlat-v0``."""

    base_name = "move_to_pose"
