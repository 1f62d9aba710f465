"""Controllers for ``DiffDriveLine-v0`` behind one interface.

>>> from agents import make_agent
>>> agent = make_agent("pid")            # also "open_loop", "lqr", "ppo"
>>> agent.reset()                        # after env.reset()
>>> action = agent.act(obs)              # doctest: +SKIP

Every agent takes the single env's observation (12 float32) and returns float32 (2,)
in [-1, 1]. Constructor keywords describe the env it runs in (defaults are the env's):
``v_ref`` (2.0 m/s), ``v_max`` (24 V), ``control_dt`` (0.05 s), ``params`` (the nominal
RobotParams, K1 = K2 = 1), ``hub_force`` ("wheel"); "pid" also takes ``gains``, "lqr"
``weights``, "rllib" (an RLlib checkpoint, needs Ray) ``checkpoint``. Importing this
package never imports torch or ray: "ppo" and "rllib" are imported on demand.
"""

from __future__ import annotations

import importlib
import inspect
from typing import Any

from agents.base import Agent

AGENTS: dict[str, tuple[str, str]] = {
    "open_loop": ("agents.open_loop", "OpenLoopAgent"),
    "pid": ("agents.pid", "PIDAgent"),
    "lqr": ("agents.lqr", "LQRAgent"),
    "ppo": ("agents.ppo", "PPOAgent"),
    "rllib": ("agents.rllib", "RLlibAgent"),  # needs ray (the rllib venv) and checkpoint=
}
"""Agent name -> (module, class), imported lazily."""
OPTIONAL_AGENTS: tuple[str, ...] = ("rllib",)
"""Agents that need more than an env: an extra install (ray) and a checkpoint."""
AGENT_NAMES: tuple[str, ...] = tuple(name for name in AGENTS if name not in OPTIONAL_AGENTS)
"""The agents ``make_agent(name)`` builds from the env's settings alone."""


def agent_class(name: str) -> type:
    """The class behind an agent name (imports its module), or ValueError listing names."""
    if not isinstance(name, str) or name not in AGENTS:
        raise ValueError(f"unknown agent {name!r}; choose one of {list(AGENTS)}")
    module, cls = AGENTS[name]
    return getattr(importlib.import_module(module), cls)


def make_agent(name: str, **kwargs: Any) -> Agent:
    """A new agent by name: "open_loop", "pid", "lqr", "ppo" or "rllib" (keywords: module doc).

    Unknown names or keywords raise ValueError listing what is allowed.
    """
    cls = agent_class(name)
    allowed = [p.name for p in inspect.signature(cls).parameters.values()
               if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)]
    has_var_keywords = any(p.kind is p.VAR_KEYWORD
                           for p in inspect.signature(cls).parameters.values())
    unknown = sorted(set(kwargs) - set(allowed))
    if unknown and not has_var_keywords:
        raise ValueError(f"agent {name!r} got unknown keyword(s) {unknown}; allowed: {allowed}")
    return cls(**kwargs)


__all__ = ["AGENT_NAMES", "OPTIONAL_AGENTS", "Agent", "agent_class", "make_agent"]
