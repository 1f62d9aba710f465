"""A trained stable-baselines3 PPO policy as an agent (the shipped one by default)."""

from __future__ import annotations

import json
import os
import pickle
from pathlib import Path
from typing import Any

import numpy as np

from agents.base import Agent
from agents.residual import check_residual, compose, make_base
from diffdrive_gym.integrations.command_history import CommandBuffer, check_length

POLICY_DIR = "policies"
MODEL_FILE = "ppo_diffdrive.zip"
STATS_FILE = "ppo_diffdrive_vecnormalize.pkl"
STATS_NAME = "vecnormalize.pkl"
"""The statistics' file name that ``scripts/train_ppo.py`` writes beside ``model.zip``."""
STATS_SUFFIX = "_vecnormalize.pkl"
"""``<stem>_vecnormalize.pkl``: the statistics beside the shipped models, best/ and checkpoints."""


SHIPPED_ENV_ID = "DiffDriveLine-v1"
"""The env whose shipped policy ``scripts/export.py`` exports by default."""
SHIPPED_POLICIES: dict[str, str] = {
    "DiffDriveLine-v0": "ppo_diffdrive",
    "DiffDriveLine-v1": "ppo_line_v1",
    "DiffDriveLineRandomized-v1": "ppo_line_v1",
    "DiffDrivePath-v0": "ppo_path",
    "DiffDriveParkingFlat-v0": "ppo_parking",
    "LineTask": "ppo_diffdrive",
    "PathTask": "ppo_path",
    "FlatParkingTask": "ppo_parking",
}
"""Env id, or else task class name -> the stem of the policy shipped for it
(``<stem>.zip``, ``<stem>.json`` with its training metadata, ``<stem>_vecnormalize.pkl``
in ``agents/policies``). The path v1 ids use the v0 path policy (same observation); the
parking policy is a residual on move_to_pose for the flat parking id."""


def shipped_policy_files(env_id_or_task: Any = None) -> tuple[Path, Path]:
    """Paths of the packaged model and its observation statistics for an env id, a task
    (instance, class or class name), or None (the v0 line policy)."""
    if env_id_or_task is None:
        key = "DiffDriveLine-v0"
    elif isinstance(env_id_or_task, str):
        key = env_id_or_task
    else:
        task = env_id_or_task
        key = (task if isinstance(task, type) else type(task)).__name__
    if key not in SHIPPED_POLICIES:
        raise ValueError(f"no PPO policy is shipped for {key!r}; shipped: "
                         f"{sorted(SHIPPED_POLICIES)} (give model_path=)")
    root = Path(__file__).resolve().parent / POLICY_DIR  # package data, installed with agents
    stem = SHIPPED_POLICIES[key]
    return root / f"{stem}.zip", root / f"{stem}{STATS_SUFFIX}"


def _env_id(env: Any) -> str | None:
    if env is None:
        return None
    from agents.base import unwrap_env

    spec = getattr(unwrap_env(env), "spec", None)
    return getattr(spec, "id", None)


def stats_path_beside(model_path: str | os.PathLike) -> Path:
    """The VecNormalize statistics saved beside a model: ``<stem>_vecnormalize.pkl`` if
    there is one (the shipped files', best/'s and the checkpoints' naming), else
    ``vecnormalize.pkl`` (beside train_ppo.py's final ``model.zip``)."""
    model_path = Path(model_path)
    beside = model_path.with_name(model_path.stem + STATS_SUFFIX)
    return beside if beside.is_file() else model_path.with_name(STATS_NAME)


def metadata_path(model_path: str | os.PathLike) -> Path:
    """The JSON written beside a model: what it was trained on (task, observation names)."""
    return Path(model_path).with_suffix(".json")


def command_history_length(env: Any) -> int:
    """L of the :class:`diffdrive_gym.integrations.sb3.CommandHistory` in an SB3 wrapper
    chain, else 0."""
    from stable_baselines3.common.vec_env import unwrap_vec_wrapper

    from diffdrive_gym.integrations.sb3 import CommandHistory

    wrapper = unwrap_vec_wrapper(env, CommandHistory)
    return 0 if wrapper is None else wrapper.length


def residual_entry(env: Any) -> dict[str, Any] | None:
    """The :class:`agents.residual_wrapper.Residual` in an SB3 wrapper chain as its metadata
    entry (``{"base": "lqr", "scale": s}``), else None."""
    from stable_baselines3.common.vec_env import unwrap_vec_wrapper

    from agents.residual_wrapper import Residual

    wrapper = unwrap_vec_wrapper(env, Residual)
    return None if wrapper is None else wrapper.metadata_entry


def training_metadata(env: Any, env_id: str) -> dict[str, Any]:
    """What a policy trained on ``env`` must find again in the env it runs in, the
    length of the command history it takes beside the observation (0: none) and the
    controller it corrects (``residual``, None: none)."""
    from agents.base import unwrap_env

    inner = unwrap_env(env)
    return {"env_id": env_id, "task": type(inner.task).__name__,
            "observation_names": list(inner.observation_names),
            "v_ref": getattr(inner.task, "v_ref", None), "v_max": inner.task.v_max,
            "control_dt": inner.task.control_dt,
            "command_history": command_history_length(env),
            "residual": residual_entry(env)}


def read_command_history(model_path: str | os.PathLike) -> int:
    """The command-history length L recorded beside a model (``metadata_path``; 0 if the
    file or the key is missing: policies trained before the key existed have none)."""
    path = metadata_path(model_path)
    if not path.is_file():
        return 0
    value = json.loads(path.read_text()).get("command_history", 0)
    return 0 if value == 0 else check_length(f"command_history in {path}", value)


def read_residual(model_path: str | os.PathLike) -> dict[str, Any] | None:
    """The controller a model corrects, ``{"base": "lqr", "scale": s}``, recorded beside
    it (``metadata_path``; None if the file or the key is missing: a plain policy)."""
    path = metadata_path(model_path)
    if not path.is_file():
        return None
    return check_residual(f"residual in {path}", json.loads(path.read_text()).get("residual"))


class PPOAgent(Agent):
    """A trained SB3 PPO policy, deterministic, with VecNormalize's observation scaling.

    Args:
        env: the env it will run in (see :class:`agents.base.Agent`); default: the
            default line env.
        model_path: an SB3 ``model.zip``; default: the policy shipped for the env's id,
            else for its task (``SHIPPED_POLICIES``; the v0 line policy without an env).
        stats_path: the VecNormalize statistics saved beside it (``vecnormalize.pkl``);
            default: the shipped one, or beside ``model_path``: ``<stem>_vecnormalize.pkl``
            if there is one (the shipped files' naming), else ``vecnormalize.pkl``.
        **settings: settings of the default line env when ``env`` is not given.

    The task, observation layout, v_ref, v_max and control_dt the policy was trained on
    are read from the JSON beside the model (``metadata_path``); an env that differs is
    refused with a ValueError. A policy trained with a command history of length L
    (``command_history`` there; :mod:`diffdrive_gym.integrations.command_history`) is given the
    observation followed by the agent's own last L commands before the previous one,
    which :meth:`~agents.base.Agent.reset` forgets. A residual policy (``residual`` there;
    :mod:`agents.residual`) corrects a base controller (the LQR; move_to_pose on the
    parking task) that the agent runs beside it: the network is given the observation,
    the base's command and the older residuals, and the action is the base's plus
    ``scale`` times the network's. ``last_input`` is what the network was last given
    ((n_in,) for one observation, (n, n_in) for a batch).

    The network runs compiled (:class:`agents.network.CompiledActor`: microseconds per
    call, the same actions as SB3's deterministic ``predict`` to float32 rounding, and a
    row's action independent of its batch); a policy it cannot express (not a plain MLP
    actor, e.g. gSDE or another features extractor) runs through ``predict``.
    """

    name = "ppo"
    reads = None  # the raw observation of any task; the model's metadata is checked

    def __init__(self, env: Any = None, *, model_path: str | os.PathLike | None = None,
                 stats_path: str | os.PathLike | None = None, **settings: Any) -> None:
        super().__init__(env, **settings)
        from agents import extra_needed_by

        with extra_needed_by("the 'ppo' agent"):
            from stable_baselines3 import PPO

        if model_path is None:
            env_id = _env_id(env)
            model_path, default_stats = shipped_policy_files(
                env_id if env_id in SHIPPED_POLICIES else self.settings.task)
        else:
            default_stats = stats_path_beside(model_path)
        model_path = Path(model_path)
        stats_path = Path(stats_path or default_stats)
        for name, path in (("model_path", model_path), ("stats_path", stats_path)):
            if not path.is_file():
                raise ValueError(f"{name} {str(path)!r} is not a file")
        self.model = PPO.load(model_path, device="cpu")
        self.command_history = read_command_history(model_path)
        self._commands = (self.remember(_Commands(1, self.command_history))
                          if self.command_history else None)
        self.residual = read_residual(model_path)
        self._check_trained_on(model_path)
        self.base = (self.remember(make_base(self.residual["base"], env, **settings))
                     if self.residual else None)
        self.last_input: np.ndarray | None = None
        with open(stats_path, "rb") as handle:
            normalizer = pickle.load(handle)
        self._mean = normalizer.obs_rms.mean.astype(np.float64)
        self._scale = 1.0 / np.sqrt(normalizer.obs_rms.var + normalizer.epsilon)
        self._clip = float(normalizer.clip_obs) if normalizer.norm_obs else np.inf
        self._normalize = bool(normalizer.norm_obs)
        self.model.policy.set_training_mode(False)
        self.network = _compiled_actor(self.model, normalizer, model_path, stats_path)
        """The compiled actor, or None (the policy runs through SB3's ``predict``)."""

    def _check_trained_on(self, model_path: Path) -> None:
        shape = self.model.observation_space.shape
        n_base = 2 if self.residual else 0
        expected = self.n_observations + n_base + 2 * self.command_history
        if shape != (expected,):
            from agents import agent_class

            base = agent_class(self.residual["base"]).__name__ if n_base else ""
            extra = "".join([f" plus the base controller's 2 ({base})" if n_base else "",
                             f" plus {2 * self.command_history} command-history inputs"
                             if self.command_history else ""])
            if not metadata_path(model_path).is_file():
                raise ValueError(
                    f"the policy takes inputs of shape {shape}, the env gives "
                    f"({self.n_observations},), and there is no {metadata_path(model_path)} "
                    "saying what else it takes (a command history, the base's command): "
                    "scripts/train_ppo.py writes it; for a model trained elsewhere, write "
                    "agents.ppo.training_metadata(env, env_id) of its training env there")
            raise ValueError(f"the policy takes inputs of shape {shape}, the env gives "
                             f"({self.n_observations},){extra}: it was trained on "
                             "another task")
        path = metadata_path(model_path)
        if not path.is_file():
            return
        trained = json.loads(path.read_text())
        task = self.settings.task
        here = {"task": type(task).__name__,
                "observation_names": list(self.settings.observation_names),
                "v_ref": getattr(task, "v_ref", None), "v_max": task.v_max,
                "control_dt": task.control_dt}
        differ = sorted(key for key, value in here.items() if trained.get(key) != value)
        if differ:
            raise ValueError(
                f"the policy {str(model_path)!r} was trained on {trained.get('env_id')} with "
                + ", ".join(f"{k}={trained.get(k)!r}" for k in differ)
                + "; this env has " + ", ".join(f"{k}={here[k]!r}" for k in differ))

    def normalize(self, obs: np.ndarray) -> np.ndarray:
        """VecNormalize's observation transform, float32."""
        obs = np.asarray(obs, dtype=np.float64)
        if self._normalize:
            obs = np.clip((obs - self._mean) * self._scale, -self._clip, self._clip)
        return obs.astype(np.float32)

    def act(self, obs: np.ndarray, rows: Any = None) -> np.ndarray:
        """The deterministic action for one observation (n_obs,): float32 (2,), or for a
        batch (n, n_obs): float32 (n, 2), in [-1, 1] (``rows``: see
        :meth:`agents.base.Agent.act`). The command history and the LQR's integrators
        (if the policy has them) are kept per row and forgotten by
        :meth:`~agents.base.Agent.reset`."""
        action = super().act(obs, rows)
        if action.ndim == 1:
            self.last_input = self.last_input[0]
        return action

    def act_rows(self, obs: np.ndarray) -> np.ndarray:
        obs = obs.astype(np.float32)
        parts = [obs]
        if self.base is not None:
            base = self.base.act(obs)
            parts.append(base)
        inputs = np.concatenate(parts, axis=1)
        if self._commands is not None:
            inputs = self._commands.extend(inputs)
        self.last_input = inputs
        if self.network is not None:
            action = self.network(inputs)
        else:
            action, _ = self.model.predict(self.normalize(inputs), deterministic=True)
            action = np.asarray(action, dtype=np.float32)
        if self._commands is not None:
            self._commands.push(action)
        if self.base is not None:
            return compose(base, action, self.residual["scale"])
        return action


class _Commands(CommandBuffer):
    """The command history of each row, as row memory (:class:`agents.base.RowMemory`)."""

    def start(self, n: int) -> None:
        CommandBuffer.__init__(self, n, self.length)

    def reset(self, rows: np.ndarray) -> None:
        self.clear(rows)

    def state(self) -> list[np.ndarray]:
        return [self._commands]

    def set_state(self, arrays: list[np.ndarray]) -> None:
        (self._commands,) = arrays
        self.n = len(self._commands)


def _compiled_actor(model: Any, normalizer: Any, model_path: Path,
                    stats_path: Path) -> Any:
    """The model's actor compiled (:class:`agents.network.CompiledActor`), or None if it
    is not one the compiled actor can express (then ``predict`` runs it)."""
    from agents.export.policy_weights import policy_weights
    from agents.network import CompiledActor

    try:
        return CompiledActor(policy_weights(model, normalizer, model_path, stats_path))
    except ValueError:
        return None
