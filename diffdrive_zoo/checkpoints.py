"""A training run's saved policies and checkpoints: written whole, loadable as agents,
resumable.

Every saved policy is a set of files that :class:`agents.ppo.PPOAgent` loads as it is
(``make_agent("ppo", env=env, model_path=<model>.zip)``): the SB3 model (weights and
optimiser state), the VecNormalize statistics beside it (``<stem>_vecnormalize.pkl``, or
``vecnormalize.pkl`` for the run's final ``model.zip``) and the JSON metadata
(``<stem>.json``: :func:`agents.ppo.training_metadata` plus ``num_timesteps``). The files
of a set are written to temporary names first and renamed together, the JSON last
(:func:`diffdrive_gym.cache.save_atomically_together`): no file is ever half-written, and a
checkpoint whose JSON exists is complete.

A checkpoint (``checkpoints/ppo_<steps>_steps.*``, taken between two PPO updates) adds
``<stem>_state.pkl``, what resuming needs that SB3 does not save
(:func:`~diffdrive_zoo.checkpoints.training_state`):
the torch, numpy and Python random generators, the training env's whole state (every
robot's state, its generators and per-episode settings, the wrappers' memories, the
VecNormalize statistics) and the evaluation history. SB3's model file holds the rest:
weights, optimiser, step count (so the learning-rate schedule continues where it was), the
last observation and episode starts.
"""

from __future__ import annotations

import dataclasses
import json
import pickle
import random
import re
import warnings
import zipfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import torch
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper

from agents.ppo import STATS_SUFFIX, metadata_path
from diffdrive_gym.cache import save_atomically_together

CHECKPOINT_DIR = "checkpoints"
CHECKPOINT_PREFIX = "ppo"  # SB3's CheckpointCallback naming: ppo_<steps>_steps.zip
STATE_SUFFIX = "_state.pkl"
STATE_FORMAT = 1
_CHECKPOINT_NAME = re.compile(rf"{CHECKPOINT_PREFIX}_(\d+)_steps\.json")


def stats_beside(model_path: Path) -> Path:
    """The statistics' name :class:`agents.ppo.PPOAgent` looks for first beside a model."""
    return model_path.with_name(model_path.stem + STATS_SUFFIX)


def save_policy(model: BaseAlgorithm, model_path: Path, metadata: Mapping[str, Any],
                stats_path: Path | None = None,
                extra: Mapping[Path, Any] | None = None) -> None:
    """Write ``model_path``, its VecNormalize statistics (``stats_path``, default
    :func:`stats_beside`), any ``extra`` {path: save(tmp)} files, then its JSON metadata
    (``metadata`` and ``num_timesteps``), all atomically and together."""
    document = json.dumps({**metadata, "num_timesteps": int(model.num_timesteps)},
                          indent=1) + "\n"
    saves = {model_path: model.save,
             stats_path or stats_beside(model_path): model.get_vec_normalize_env().save,
             **(extra or {}),
             metadata_path(model_path): lambda tmp: Path(tmp).write_text(document)}
    save_atomically_together(saves)


# ---------------------------------------------------------------------- the run's checkpoints

@dataclasses.dataclass(frozen=True)
class Checkpoint:
    """The files of the checkpoint taken after ``steps`` env steps."""

    directory: Path
    steps: int

    @property
    def model(self) -> Path:
        return self.directory / f"{CHECKPOINT_PREFIX}_{self.steps}_steps.zip"

    @property
    def stats(self) -> Path:
        return stats_beside(self.model)

    @property
    def state(self) -> Path:
        return self.model.with_name(self.model.stem + STATE_SUFFIX)

    @property
    def metadata(self) -> Path:
        return metadata_path(self.model)

    def files(self) -> list[Path]:
        """All its files, the one that marks it complete (the metadata) first."""
        return [self.metadata, self.model, self.stats, self.state]

    def is_complete(self) -> bool:
        return (all(path.is_file() for path in self.files())
                and zipfile.is_zipfile(self.model))

    def remove(self) -> None:
        for path in self.files():
            path.unlink(missing_ok=True)


def checkpoints(directory: Path) -> list[Checkpoint]:
    """The complete checkpoints in ``directory``, oldest first."""
    found = [Checkpoint(directory, int(match.group(1)))
             for match in (_CHECKPOINT_NAME.fullmatch(p.name) for p in directory.glob("*.json"))
             if match] if directory.is_dir() else []
    return sorted((c for c in found if c.is_complete()), key=lambda c: c.steps)


def newest_checkpoint(directory: Path) -> Checkpoint | None:
    """The newest complete checkpoint in ``directory``, or None."""
    complete = checkpoints(directory)
    return complete[-1] if complete else None


def rotate(directory: Path, keep: int) -> None:
    """Keep the newest ``keep`` complete checkpoints; remove the older ones and any
    incomplete one older than the newest (a set a kill interrupted)."""
    complete = checkpoints(directory)
    for old in complete[:-keep]:
        old.remove()
    if complete:
        newest = complete[-1].steps
        for model in directory.glob(f"{CHECKPOINT_PREFIX}_*_steps.zip"):
            match = re.fullmatch(rf"{CHECKPOINT_PREFIX}_(\d+)_steps\.zip", model.name)
            if match and int(match.group(1)) < newest:
                candidate = Checkpoint(directory, int(match.group(1)))
                if not candidate.is_complete():
                    candidate.remove()


# --------------------------------------------------------------------- state for resuming

def _env_layers(env: VecEnv) -> list[VecEnv]:
    layers = [env]
    while isinstance(layers[-1], VecEnvWrapper):
        layers.append(layers[-1].venv)
    return layers


def env_state(env: VecEnv) -> bytes | None:
    """The whole mutable state of an SB3 env chain (each wrapper's attributes but its
    inner env and SB3's class-attribute table; the base env's all), pickled with each
    layer's class name; None (with a warning) if some part cannot be pickled: a run
    resumed from it then starts new episodes."""
    layers = []
    for layer in _env_layers(env):
        state = dict(vars(layer))
        if isinstance(layer, VecEnvWrapper):
            state.pop("venv")
            state.pop("class_attributes", None)
        layers.append((type(layer).__qualname__, state))
    try:
        return pickle.dumps(layers)
    except (pickle.PicklingError, TypeError, AttributeError) as error:
        warnings.warn(f"the training env's state cannot be saved ({error}); a run resumed "
                      "from this checkpoint starts new episodes", RuntimeWarning, stacklevel=2)
        return None


def restore_env_state(env: VecEnv, blob: bytes) -> None:
    """Put the state :func:`env_state` saved back into an env chain built the same way
    (ValueError if its layers differ)."""
    layers = _env_layers(env)
    saved = pickle.loads(blob)
    names = [type(layer).__qualname__ for layer in layers]
    if [name for name, _ in saved] != names:
        raise ValueError(f"the checkpoint's env is {[name for name, _ in saved]}, this one "
                         f"{names}: it was built another way")
    for layer, (_, state) in zip(layers, saved, strict=True):
        vars(layer).update(state)


def random_state() -> dict[str, Any]:
    """The torch, numpy (global) and Python random generators' states: PPO draws its
    actions from torch and shuffles its minibatches with numpy."""
    return {"torch": torch.get_rng_state(),
            "numpy": np.random.get_state(),  # noqa: NPY002  (SB3's RolloutBuffer uses it)
            "python": random.getstate()}


def restore_random_state(state: Mapping[str, Any]) -> None:
    """Set the generators to what :func:`random_state` returned."""
    torch.set_rng_state(state["torch"])
    np.random.set_state(state["numpy"])  # noqa: NPY002
    random.setstate(state["python"])


def training_state(model: BaseAlgorithm, evaluation: Mapping[str, Any]) -> dict[str, Any]:
    """What :func:`restore_training_state` needs beside SB3's model file."""
    return {"format": STATE_FORMAT, "num_timesteps": int(model.num_timesteps),
            "random": random_state(), "env": env_state(model.get_env()),
            "evaluation": dict(evaluation)}


def restore_training_state(model: BaseAlgorithm, state: Mapping[str, Any]) -> bool:
    """Restore a loaded model's env and generators; True if the env's state was saved
    (else the env is left to SB3, which resets it: new episodes)."""
    if state.get("format") != STATE_FORMAT:
        raise ValueError(f"checkpoint state format {state.get('format')!r}, expected "
                         f"{STATE_FORMAT}")
    if state["num_timesteps"] != model.num_timesteps:
        raise ValueError(f"the checkpoint's state is of step {state['num_timesteps']}, its "
                         f"model of step {model.num_timesteps}")
    restored = state["env"] is not None
    if restored:
        restore_env_state(model.get_env(), state["env"])
    else:
        model._last_obs = None  # the fresh env's observation is not the saved one
    restore_random_state(state["random"])
    return restored


def save_checkpoint(model: BaseAlgorithm, checkpoint: Checkpoint, metadata: Mapping[str, Any],
                    evaluation: Mapping[str, Any]) -> None:
    """Write every file of ``checkpoint`` (JSON last)."""
    blob = pickle.dumps(training_state(model, evaluation))
    save_policy(model, checkpoint.model, metadata,
                extra={checkpoint.state: lambda tmp: Path(tmp).write_bytes(blob)})


def read_state(checkpoint: Checkpoint) -> dict[str, Any]:
    """A checkpoint's resume state (:func:`training_state`); it is a pickle, so only read
    checkpoints you wrote (as for SB3's own model files)."""
    with open(checkpoint.state, "rb") as handle:
        return pickle.load(handle)


__all__ = ["CHECKPOINT_DIR", "Checkpoint", "checkpoints", "env_state", "newest_checkpoint",
           "random_state", "read_state", "restore_env_state", "restore_random_state",
           "restore_training_state", "rotate", "save_checkpoint", "save_policy",
           "stats_beside", "training_state"]
