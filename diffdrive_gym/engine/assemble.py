"""Assemble a task's terms into its compiled step (one numba module per task structure).

:func:`task_kernels` writes the source of the four task-specific functions that the
shared step (:mod:`diffdrive_gym.engine.step`) calls, from the task's terms:

- ``observe_robot``: one line per observation term, clipped to the observation bound;
- ``reward_robot``: each reward term's value into ``terms``, then
  prod(gates) * (sum of weighted summands) * prod(1 - w penalty);
- ``status_robot``: the termination terms in order;
- ``reference_errors``: the task's reference geometry.

The terms' own settings and the reward weights are not baked into the source: they are
read from one float64 vector ``q`` (``TaskKernels.q``) through named constants
(``Q_OBS_<TERM>_<PARAM>``, ``Q_REWARD_...``, ``Q_DONE_...``, ``W_<REWARD TERM>``), so
changing a weight or a limit between episodes needs no recompilation. Observation and
reward-term slots are named ``OBS_<TERM>`` and ``RT_<TERM>``.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from pathlib import Path
from types import ModuleType

import numpy as np

from diffdrive_gym.engine import step
from diffdrive_gym.engine.slots import SLOT_CONSTANTS
from diffdrive_gym.engine.terms import ObservationTerm, RewardTerm, TerminationTerm
from diffdrive_gym.simulation import core
from diffdrive_gym.simulation.codegen import load_kernels, module_path
from diffdrive_gym.tasks.tracking.task import TrackingTask

_ARGS = "s, p, settings, errors, memory, action"


def _upper(name: str) -> str:
    return name.upper()


@dataclasses.dataclass(frozen=True)
class Layout:
    """Where each term's settings sit in ``q`` and each observation / reward term's slot.

    Attributes:
        q_names: the named constant of each entry of ``q``, in order.
        structure: what decides the compiled module (term names, functions, settings
            names, kinds, the reference); two tasks with equal structure share it.
    """

    q_names: tuple[str, ...]
    structure: tuple


def _term_arguments(prefix: str, term) -> tuple[list[str], list[str]]:
    names = [f"Q_{prefix}_{_upper(term.name)}_{_upper(key)}" for key in term.params]
    return names, [f"q[{name}]" for name in names]


def _check_unique(kind: str, items: Sequence) -> None:
    names = [item.name for item in items]
    duplicates = sorted({name for name in names if names.count(name) > 1})
    if duplicates:
        raise ValueError(f"{kind} term names must be unique, got {duplicates} twice")


def _sources(task: TrackingTask) -> tuple[list[str], dict[str, int], Layout]:
    """Generated source, its named constants, and the ``q`` layout of a task."""
    observations = task.observation_terms()
    rewards = task.reward_terms()
    terminations = task.termination_terms()
    for kind, items in (("observation", observations), ("reward", rewards),
                        ("termination", terminations)):
        _check_unique(kind, items)
    q_names: list[str] = []
    constants: dict[str, int] = {}

    lines = ["@kernel()", f"def observe_robot({_ARGS}, q, obs):",
             "    bound = settings[SET_OBSERVATION_BOUND]"]
    for k, term in enumerate(observations):
        names, args = _term_arguments("OBS", term)
        q_names += names
        constants[f"OBS_{_upper(term.name)}"] = k
        call = f"{term.function.__name__}({', '.join([_ARGS, *args])})"
        lines.append(f"    obs[OBS_{_upper(term.name)}] = clip({call}, bound)")
    observe = "\n".join(lines) + "\n"

    lines = ["@kernel()", f"def reward_robot({_ARGS}, q, terms):"]
    gates, summands, penalties = [], [], []
    for k, term in enumerate(rewards):
        names, args = _term_arguments("REWARD", term)
        q_names += names
        slot = f"RT_{_upper(term.name)}"
        constants[slot] = k
        call = f"{term.function.__name__}({', '.join([_ARGS, *args])})"
        lines.append(f"    terms[{slot}] = {call}")
        if term.kind == "gate":
            gates.append(f"terms[{slot}]")
            continue
        weight = f"W_{_upper(term.name)}"
        q_names.append(weight)
        if term.kind == "sum":
            summands.append(f"q[{weight}] * terms[{slot}]")
        else:
            penalties.append(f"(1.0 - q[{weight}] * terms[{slot}])")
    factors = [*gates, *([f"({' + '.join(summands)})"] if summands else []), *penalties]
    lines.append(f"    return {' * '.join(factors) if factors else '1.0'}")
    reward = "\n".join(lines) + "\n"

    lines = ["@kernel()", f"def status_robot({_ARGS}, q):"]
    for k, term in enumerate(terminations, start=1):
        names, args = _term_arguments("DONE", term)
        q_names += names
        lines += [f"    if {term.function.__name__}({', '.join([_ARGS, *args])}):",
                  f"        return {k}"]
    lines.append("    return STATUS_RUNNING")
    status = "\n".join(lines) + "\n"

    constants.update({name: k for k, name in enumerate(q_names)})
    constants["STATUS_NON_FINITE"] = len(terminations) + 1
    constants.update(task.reference.constants)
    alias = f"reference_errors = {task.reference.errors.__name__}\n"
    structure = (
        type(task).__qualname__, task.reference.name,
        tuple((t.name, t.function, tuple(t.params)) for t in observations),
        tuple((t.name, t.function, t.kind, tuple(t.params)) for t in rewards),
        tuple((t.name, t.function, tuple(t.params)) for t in terminations),
    )
    return [alias, observe, reward, status], constants, Layout(tuple(q_names), structure)


def q_values(task: TrackingTask, layout: Layout) -> np.ndarray:
    """The task's current term settings and weights as the ``q`` vector (float64)."""
    values: dict[str, float] = {}
    for prefix, items in (("OBS", task.observation_terms()), ("REWARD", task.reward_terms()),
                          ("DONE", task.termination_terms())):
        for term in items:
            names, _ = _term_arguments(prefix, term)
            values.update(zip(names, term.params.values(), strict=True))
            if isinstance(term, RewardTerm) and term.kind != "gate":
                values[f"W_{_upper(term.name)}"] = term.weight
    return np.array([values[name] for name in layout.q_names], dtype=np.float64)


def _functions(task: TrackingTask) -> list[Callable]:
    seen: dict[Callable, None] = {}
    for term in (*task.observation_terms(), *task.reward_terms(), *task.termination_terms()):
        seen.setdefault(term.function)
    return list(seen)


@dataclasses.dataclass(frozen=True)
class TaskKernels:
    """The compiled step of one task structure and hub-force law.

    Attributes:
        module: the kernel module (``step_batch``, ``observe_rows``, ...).
        layout: the ``q`` layout (:func:`q_values` fills it for a task).
        observation_names, reward_names, termination_reasons: the task's names.
    """

    module: ModuleType
    layout: Layout
    observation_names: tuple[str, ...]
    reward_names: tuple[str, ...]
    termination_reasons: tuple[str, ...]


_compiled: dict[tuple, TaskKernels] = {}


def _module_inputs(task: TrackingTask) -> tuple[list[Callable | str], dict[str, int], Layout]:
    generated, constants, layout = _sources(task)
    reference = task.reference
    functions: list[Callable | str] = [
        core.rk4_step, step.clip, *reference.helpers, reference.errors,
        *_functions(task), *generated, step.measure, step.next_uniform,
        step.next_gaussian, step.sense, step.delayed, step.observe_rows, step.step_batch,
    ]
    return functions, {**SLOT_CONSTANTS, **constants}, layout


def task_module_path(task: TrackingTask, hub_force: str) -> Path:
    """Where the task's compiled module is cached (its name hashes every input)."""
    functions, constants, _ = _module_inputs(task)
    return module_path(hub_force, functions, constants)


def task_kernels(task: TrackingTask, hub_force: str) -> TaskKernels:
    """The compiled step for ``task`` under ``hub_force`` (cached per task structure)."""
    functions, constants, layout = _module_inputs(task)
    key = (layout.structure, hub_force)
    if key not in _compiled:
        module = load_kernels(hub_force, functions, constants)
        _compiled[key] = TaskKernels(
            module, layout, task.observation_names(),
            tuple(t.name for t in task.reward_terms()), task.termination_reasons())
    return _compiled[key]


__all__ = ["Layout", "ObservationTerm", "RewardTerm", "TaskKernels", "TerminationTerm",
           "q_values", "task_kernels"]
