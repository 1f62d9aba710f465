"""Controllers for the diffdrive-gym tasks behind one interface.

>>> import gymnasium as gym, diffdrive_gym
>>> from agents import make_agent
>>> env = gym.make("DiffDriveLine-v0")
>>> agent = make_agent("pid", env=env)   # also "open_loop", "lqr", "pure_pursuit", "ppo"
>>> obs, info = env.reset(seed=0)
>>> agent.reset()                        # after env.reset()
>>> action = agent.act(obs)

Every agent is built from the env it runs in (``env=``: single env, vector env, SB3
adapter or any wrapper), reading the task, the nominal robot and the hub-force law from
it; without an env it assumes the default ``DiffDriveLine-v0`` (whose ``v_ref``,
``v_max``, ``control_dt``, ``params`` and ``hub_force`` may then be given). Each takes
one observation and returns float32 (2,) in [-1, 1], or a vector env's batch (n, n_obs)
and returns (n, 2), keeping its memory (integrators, command history) per row, exactly
as n agents would; ``reset()`` forgets every row, ``reset(rows)`` the given ones (indices
or a mask: the envs a vector env restarted), and ``act(obs, rows=...)`` acts on some rows
of the batch only::

    venv = gym.make_vec("DiffDriveLine-v1", num_envs=64, vectorization_mode="vector_entry_point")
    agent = make_agent("lqr", env=venv)
    obs, _ = venv.reset(seed=0)
    agent.reset()
    actions = agent.act(obs)                 # (64, 2)

"pid" also takes
``gains``, "lqr" ``weights``, ``integral_band`` and ``curvature_lead``, "pure_pursuit"
``gains``, "ppo" ``model_path`` and ``stats_path``. Every agent works on the line task
(``DiffDriveLine-v0``) and the path task (``DiffDrivePath-v0``); "ppo" picks the shipped
policy of the env's task. An agent reads its task's decoding (``task.decoder``): one
that follows a reference refuses a task whose observation decodes to something else
(the parking task) with a ValueError. "rllib" takes ``checkpoint`` (an RLlib checkpoint; needs Ray,
the ``rllib`` extra). Importing this package never imports torch or ray: "ppo" and
"rllib" are imported on demand, and without their extra installed ``make_agent`` raises
:class:`MissingExtraError` naming it (``pip install "diffdrive-gym[train]"``).
"""

from __future__ import annotations

import contextlib
import importlib
import inspect
from collections.abc import Iterator
from typing import Any

from agents.base import Agent

AGENTS: dict[str, tuple[str, str]] = {
    "open_loop": ("agents.open_loop", "OpenLoopAgent"),
    "pid": ("agents.pid", "PIDAgent"),
    "lqr": ("agents.lqr", "LQRAgent"),
    "pure_pursuit": ("agents.pure_pursuit", "PurePursuitAgent"),
    "move_to_pose": ("agents.move_to_pose", "MoveToPoseAgent"),  # the parking task
    "ppo": ("agents.ppo", "PPOAgent"),
    "rllib": ("agents.rllib", "RLlibAgent"),  # needs ray (the rllib venv) and checkpoint=
}
"""Agent name -> (module, class), imported lazily."""
OPTIONAL_AGENTS: tuple[str, ...] = ("rllib",)
"""Agents that need more than an env: an extra install (ray) and a checkpoint."""
PARKING_AGENTS: tuple[str, ...] = ("move_to_pose",)
"""The agents of the parking task (a goal task): they need ``env=`` a parking env."""
AGENT_NAMES: tuple[str, ...] = tuple(name for name in AGENTS
                                     if name not in (*OPTIONAL_AGENTS, *PARKING_AGENTS))
"""The agents of the tracking tasks that ``make_agent(name)`` builds from the env's
settings alone (without an env: the default line env's)."""


EXTRAS: dict[str, str] = {
    "stable_baselines3": "train", "torch": "train", "yaml": "train", "matplotlib": "train",
    "tensorboard": "train", "ray": "rllib", "onnx": "export", "onnxruntime": "export",
    "pygame": "render", "moviepy": "render",
}
"""A module imported on demand -> the extra of diffdrive-gym (pyproject.toml) installing it."""


class MissingExtraError(ModuleNotFoundError):
    """A module that an extra of diffdrive-gym installs is missing; the message names the
    extra and the command that installs it."""


@contextlib.contextmanager
def extra_needed_by(needed_by: str) -> Iterator[None]:
    """Turn a ModuleNotFoundError in the block, for a module an extra installs
    (:data:`EXTRAS`), into a :class:`MissingExtraError` saying that ``needed_by`` needs it
    and which extra to install; any other passes unchanged."""
    try:
        yield
    except MissingExtraError:
        raise
    except ModuleNotFoundError as error:
        module = (error.name or "").partition(".")[0]
        extra = EXTRAS.get(module)
        if extra is None:
            raise
        where = (" (in a virtual environment of its own: Ray pins gymnasium)"
                 if extra == "rllib" else "")
        raise MissingExtraError(f"{needed_by} needs {module}, which the {extra!r} extra "
                                f"installs: pip install \"diffdrive-gym[{extra}]\"{where}",
                                name=error.name) from error


def agent_class(name: str) -> type:
    """The class behind an agent name (imports its module), or ValueError listing names."""
    if not isinstance(name, str) or name not in AGENTS:
        raise ValueError(f"unknown agent {name!r}; choose one of {list(AGENTS)}")
    module, cls = AGENTS[name]
    with extra_needed_by(f"the {name!r} agent"):
        return getattr(importlib.import_module(module), cls)


def _keywords(function: Any) -> list[str]:
    return [p.name for p in inspect.signature(function).parameters.values()
            if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY) and p.name != "self"]


def make_agent(name: str, env: Any = None, **kwargs: Any) -> Agent:
    """A new agent by name, built from ``env`` (keywords: see the module docstring).

    Unknown names or keywords raise ValueError listing what is allowed.
    """
    cls = agent_class(name)
    allowed = sorted({*_keywords(cls), *_keywords(Agent.__init__)} - {"env"})
    unknown = sorted(set(kwargs) - set(allowed))
    if unknown:
        raise ValueError(f"agent {name!r} got unknown keyword(s) {unknown}; allowed: {allowed}")
    with extra_needed_by(f"the {name!r} agent"):
        return cls(env, **kwargs)


__all__ = ["AGENT_NAMES", "EXTRAS", "OPTIONAL_AGENTS", "PARKING_AGENTS", "Agent",
           "MissingExtraError", "agent_class", "extra_needed_by", "make_agent"]
