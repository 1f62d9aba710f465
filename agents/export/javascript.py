"""The agents for the browser page: their settings as JSON for ``agents.js``.

Every number is read from the Python agent built for the env (``make_agent(name,
env=env)``): the PID gains and integrator limits, the LQR design (gain, operating point,
anti-windup) of :func:`agents.lqr.design`, the open loop's action, the PPO policy's
network and VecNormalize statistics (:func:`agents.export.policy_weights.load_policy_weights`),
its command history and the LQR it corrects. ``agents.js`` (package data beside this
file) runs them with the same arithmetic as ``act`` in Python, decoding the observation
with the env's observation terms' decoders; ``tests/test_web_browser.py`` checks the
actions against ``make_agent(name, env=env).act`` episode by episode.
"""

from __future__ import annotations

import dataclasses
import json
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from diffdrive_gym.render.web import float32_base64, float64_base64

AGENTS_JS = Path(__file__).resolve().parent / "agents.js"
"""The JavaScript of the agents (``window.diffdrive.makeAgent``)."""

WEB_AGENTS: tuple[str, ...] = ("open_loop", "pid", "lqr", "ppo", "move_to_pose")
"""The agents the page offers, each for the tasks it can run (:func:`family_agents`)."""

DECODERS: tuple[str, ...] = ("scaled", "unscaled", "relative_speed", "wheel_rate",
                             "wheel_rate_per_scale")
"""The observation terms' decoders ``agents.js`` knows (diffdrive_gym.engine.terms)."""
FAMILY_KEYS: tuple[str, ...] = ("decoders", "curvature_preview", "goal")
"""What every agent of a task family shares (sent once per family)."""


def family_agents(task: Any) -> tuple[str, ...]:
    """The agents of :data:`WEB_AGENTS` that can run ``task``: those whose class reads
    what the task's decoding gives (``Agent.reads``, ``Task.MEASUREMENT``; PPO: the
    tracking tasks, whose policies the page runs)."""
    from agents import agent_class
    from agents.base import Agent

    measurement = type(task).MEASUREMENT
    names = []
    for name in WEB_AGENTS:
        reads = Agent.reads if name == "ppo" else agent_class(name).reads
        if reads is None or (measurement is not None and issubclass(measurement, reads)):
            names.append(name)
    return tuple(names)


def _integrator(integrator: Any) -> dict[str, float | None]:
    band = integrator.band
    return {"dt": integrator.dt, "limit": integrator.limit,
            "band": None if not np.isfinite(band) else band}


def _goal_layout(decoder: Any) -> dict[str, Any] | None:
    """How a goal task's decoding reads the Dict observation (``GoalDecoder``): the goal
    vectors' scales and the length of the robot's own part; None for other decodings."""
    from diffdrive_gym.tasks.parking import quantities
    from diffdrive_gym.tasks.parking.decoding import GoalDecoder

    if not isinstance(decoder, GoalDecoder):
        return None
    if decoder.flat:
        raise ValueError("agents.js decodes the goal env's Dict observation, not the flat one")
    return {"position_scale": quantities.POSITION_SCALE,
            "speed_scale": quantities.SPEED_SCALE,
            "n_own": len(decoder.terms) - 2 * quantities.GOAL_SIZE,
            "goal_size": quantities.GOAL_SIZE}


def _settings(agent: Any) -> dict[str, Any]:
    """What every agent reads from its env: speeds, the nominal robot, the decoders (and
    a goal task's goal layout)."""
    s = agent.settings
    goal = _goal_layout(s.decoder)
    decoders = []
    for term in s.observation_terms:
        name = None if term.decode is None else term.decode.__name__
        if name is not None and name not in DECODERS:
            raise ValueError(f"observation term {term.name!r} decodes with {name}, which "
                             f"agents.js does not know (known: {list(DECODERS)})")
        decoders.append({"name": term.name, "decode": name, "params": dict(term.params)})
    return {"v_ref": None if goal else s.v_ref, "v_max": s.v_max,
            "control_dt": s.control_dt,
            "params": {name: getattr(s.params, name) for name in ("r", "w", "K1", "K2")},
            "decoders": decoders, "goal": goal,
            "curvature_preview": [[name, distance] for name, distance
                                  in getattr(s.task, "CURVATURE_PREVIEW", ())]}


def _shared_decoders(agents: list[dict[str, Any]]) -> dict[str, Any]:
    """Move each spec's decoder table into one per task family (the specs keep its key)."""
    tables: dict[str, Any] = {}
    for spec in agents:
        settings = spec["settings"]
        shared = {key: settings.pop(key) for key in FAMILY_KEYS}
        tables.setdefault(spec["family"], shared)
    return tables


def _lqr(agent: Any) -> dict[str, Any]:
    from agents.lqr import _CURRENTS, _RATES

    design = agent.design
    return {"gain": design.gain.tolist(), "rate0": design.state[_RATES].tolist(),
            "current0": design.state[_CURRENTS].tolist(), "volts0": design.volts.tolist(),
            "curvature_lead": agent.curvature_lead,
            "cross_track_integral": _integrator(agent.cross_track_integral),
            "speed_integral": _integrator(agent.speed_integral)}


def agent_spec(name: str, env: Any) -> dict[str, Any]:
    """The JSON settings of agent ``name`` built for ``env`` (a PPO policy by its stem)."""
    from agents import make_agent

    agent = make_agent(name, env=env)
    spec: dict[str, Any] = {"agent": name, "settings": _settings(agent)}
    if name == "open_loop":
        spec["action"] = agent.act(np.zeros(agent.n_observations)).tolist()
    elif name == "pid":
        spec["gains"] = {field: getattr(agent.gains, field)
                         for field in agent.gains.__dataclass_fields__}
        spec["cross_track_integral"] = _integrator(agent.cross_track_integral)
        spec["speed_integral"] = _integrator(agent.speed_integral)
    elif name == "lqr":
        spec.update(_lqr(agent))
    elif name == "move_to_pose":
        spec["gains"] = dataclasses.asdict(agent.gains)
        spec["stop_distance"] = agent._stop_distance  # the gains' fractions of the task's
        spec["stop_heading"] = agent._stop_heading    # tolerances, as the agent computed them
    else:
        raise ValueError(f"agent {name!r} has no JavaScript version; the page offers "
                         f"{list(WEB_AGENTS)}")
    return spec


def ppo_spec(env: Any) -> dict[str, Any]:
    """The JSON settings of ``make_agent("ppo", env=env)`` without loading torch: its
    policy (by stem), command history, residual scale and the LQR it corrects, built
    as ``PPOAgent`` builds it (``agents.residual.make_base``)."""
    from agents.open_loop import OpenLoopAgent
    from agents.ppo import read_command_history, read_residual
    from agents.residual import make_base

    model_path = shipped_policy_path(env)
    residual = read_residual(model_path)
    return {"agent": "ppo", "settings": _settings(OpenLoopAgent(env)),
            "policy": model_path.stem,
            "command_history": read_command_history(model_path),
            "residual_scale": residual["scale"] if residual else 0.0,
            "base": _lqr(make_base(residual["base"], env)) if residual else None}


def configured_env(env_id: str, task: Any, params: Any, hub_force: str) -> Any:
    """What an agent reads from an env (its task, nominal robot, hub-force law and id),
    without the env's compiled step: ``make_agent(name, env=configured_env(...))`` builds
    the agent ``make_agent(name, env=gym.make(env_id, hub_force=..., params=...,
    v_ref=...))`` would, for each of the page's many configurations, without compiling a
    kernel module for each hub-force law."""
    import types

    import gymnasium as gym

    from diffdrive_gym.envs.base import TaskEnvMixin

    class Settings(TaskEnvMixin):  # the mixin's task, params and hub_force read .batch
        pass

    env = Settings()
    env.batch = types.SimpleNamespace(task=task, tasks=[task], params_nominal=params,
                                      hub_force=hub_force)
    env.spec = gym.spec(env_id)
    return env


def agents_bundle(env_ids: Sequence[str], hub_forces: Sequence[str], d_choices: Sequence[float],
                  v_ref_choices: Sequence[float]) -> dict[str, Any]:
    """Every agent the page offers, for each env family, hub-force law, centre-of-mass
    offset d and v_ref it offers (PPO at the v_ref its policy was trained on), and the
    PPO policies: ``diffdrive.registerAgents`` takes it."""
    import gymnasium as gym

    from diffdrive_gym.simulation.layout import PARAMETER_NAMES, check_hub_force
    from diffdrive_gym.simulation.params import RobotParams

    agents, policies, families = [], {}, set()
    for env_id in env_ids:
        with warnings.catch_warnings():  # the page offers the v0 ids on purpose
            warnings.simplefilter("ignore", DeprecationWarning)
            probe = gym.make(env_id)
        task = probe.unwrapped.task
        family = type(task).__name__
        names = family_agents(task)
        policy_path = shipped_policy_or_none(probe) if "ppo" in names else None
        probe.close()
        trained_v_ref = None
        if policy_path is not None:
            if policy_path.stem not in policies:
                policies[policy_path.stem] = policy_spec(policy_path)
            trained_v_ref = policies[policy_path.stem]["trained"]["v_ref"]
        has_v_ref = hasattr(task, "v_ref")  # a tracking task: its agents per target speed
        for law in map(check_hub_force, hub_forces):
            for d in d_choices:
                for v_ref in (v_ref_choices if has_v_ref else (None,)):
                    if family in families and v_ref != trained_v_ref:
                        continue
                    params = RobotParams(d=d)
                    settings = task.replace(v_ref=v_ref) if has_v_ref else task
                    env = configured_env(env_id, settings, params, law)
                    key = {"family": family, "hub_force": law, "v_ref": v_ref,
                           "params": [getattr(params, n) for n in PARAMETER_NAMES]}
                    if family not in families:
                        agents += [{**key, **agent_spec(name, env)}
                                   for name in names if name != "ppo"]
                    if policy_path is not None and v_ref == trained_v_ref:
                        agents.append({**key, "env": env_id, **ppo_spec(env)})
        families.add(family)
    return {"agents": agents, "policies": policies, "families": _shared_decoders(agents)}


def shipped_policy_or_none(env: Any) -> Path | None:
    """The PPO policy shipped for ``env`` (:func:`shipped_policy_path`), or None when none
    is shipped for its task.

    The hook for a learned policy of the parking task's Dict id (the shipped one is for
    the flat id, ``DiffDriveParkingFlat-v0``): once ``agents.ppo.SHIPPED_POLICIES`` names
    a policy file for ``DiffDriveParking-v0`` and the file exists, the page offers it,
    provided that ``agents.js``'s PPO is given
    the network's input for a Dict observation (it refuses one today, saying so:
    SB3's ``MultiInputPolicy`` concatenates the Dict's parts in its sorted keys' order,
    which is ``diffdrive.flattenObservation``'s) and :func:`policy_spec` can read the
    policy's feature extractor."""
    try:
        path = shipped_policy_path(env)
    except ValueError:
        return None
    return path if path.is_file() else None


def shipped_policy_path(env: Any) -> Path:
    """The policy ``make_agent("ppo", env=env)`` loads (``agents.ppo.SHIPPED_POLICIES``)."""
    from agents.base import EnvSettings
    from agents.ppo import SHIPPED_POLICIES, _env_id, shipped_policy_files

    env_id = _env_id(env)
    key = env_id if env_id in SHIPPED_POLICIES else EnvSettings.from_env(env).task
    return shipped_policy_files(key)[0]


def policy_spec(model_path: str | Path) -> dict[str, Any]:
    """A PPO policy file as JSON: normalisation, layers (float32, base64), history."""
    from agents.export.policy_weights import load_policy_weights
    from agents.ppo import metadata_path

    weights = load_policy_weights(model_path)
    layers = []
    for layer in (*weights.hidden, weights.action):
        if layer.activation not in ("tanh", "relu", "identity", "elu", "leaky_relu"):
            raise ValueError(f"activation {layer.activation!r} has no JavaScript version")
        n_out, n_in = layer.weight.shape
        layers.append({"n_in": n_in, "n_out": n_out, "activation": layer.activation,
                       "alpha": layer.alpha, "weight": float32_base64(layer.weight),
                       "bias": float32_base64(layer.bias)})
    trained = json.loads(metadata_path(model_path).read_text()) \
        if metadata_path(model_path).is_file() else {}
    return {"n_obs": weights.n_obs, "normalize": weights.normalize,
            "obs_mean": float64_base64(weights.obs_mean),
            "obs_scale": float64_base64(weights.obs_scale),
            "obs_clip": weights.obs_clip if np.isfinite(weights.obs_clip) else None,
            "layers": layers, "squash": weights.squash,
            "command_history": weights.command_history,
            "residual_scale": weights.residual_scale,
            "trained": {key: trained.get(key) for key in
                        ("env_id", "task", "observation_names", "v_ref", "v_max",
                         "control_dt")}}
