"""Assemble a task into its compiled step (one numba module per task structure).

:func:`task_kernels` writes the source of the task-specific functions that the shared
step (:mod:`diffdrive_gym.engine.step`) calls, from the task's declarations:

- ``observe_robot``: one line per observation term, clipped to the observation bound;
- ``status_robot``: the termination terms in order;
- ``reward_robot``: each reward term's value into ``terms``, then
  prod(gates) * (sum of weighted summands) * prod(1 - w penalty) - sum(w cost)
  + sum(w bonus, paid when its termination fired);
- ``task_measure``, ``task_derive``, ``task_remember``: the task's kernels, by alias;
- ``task_quantity_noise``: one line per measured quantity, in declaration order.

The terms' own settings and the reward weights are not baked into the source: they are
read from one float64 row ``term_settings`` (``TaskKernels.term_settings_index``)
through named constants (``TS_OBS_<TERM>_<PARAM>``, ``TS_REWARD_...``, ``TS_DONE_...``,
``W_<REWARD TERM>``), so changing a weight or a limit between episodes needs no
recompilation. Observation and reward-term slots are named ``OBS_<TERM>`` and
``RT_<TERM>``.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from pathlib import Path
from types import ModuleType

import numpy as np

from diffdrive_gym.engine import step
from diffdrive_gym.engine.slots import SLOT_CONSTANTS
from diffdrive_gym.engine.task import Task
from diffdrive_gym.engine.terms import ObservationTerm, RewardTerm, TerminationTerm
from diffdrive_gym.simulation import core
from diffdrive_gym.simulation.codegen import load_kernels, module_path

_ARGS = "s, p, settings, quantities, memory, action"


def _upper(name: str) -> str:
    return name.upper()


@dataclasses.dataclass(frozen=True)
class TermSettingsIndex:
    """Where each term's settings sit in the ``term_settings`` row.

    Attributes:
        names: the named constant of each entry of ``term_settings``, in order.
        structure: what decides the compiled module (the task class, its geometry, the
            terms' names, functions, settings names and kinds); two tasks with equal
            structure share it.
    """

    names: tuple[str, ...]
    structure: tuple


def _term_arguments(prefix: str, term) -> tuple[list[str], list[str]]:
    names = [f"TS_{prefix}_{_upper(term.name)}_{_upper(key)}" for key in term.params]
    return names, [f"term_settings[{name}]" for name in names]


def _check_unique(kind: str, items: Sequence) -> None:
    names = [item.name for item in items]
    duplicates = sorted({name for name in names if names.count(name) > 1})
    if duplicates:
        raise ValueError(f"{kind} term names must be unique, got {duplicates} twice")


def _call(term, args: list[str]) -> str:
    return f"{term.function.__name__}({', '.join([_ARGS, *args])})"


def _observe_source(observations: Sequence[ObservationTerm], names: list[str],
                    constants: dict[str, int]) -> str:
    lines = ["@kernel()", f"def observe_robot({_ARGS}, term_settings, obs):",
             "    bound = settings[SET_OBSERVATION_BOUND]"]
    for k, term in enumerate(observations):
        keys, args = _term_arguments("OBS", term)
        names += keys
        constants[f"OBS_{_upper(term.name)}"] = k
        lines.append(f"    obs[OBS_{_upper(term.name)}] = clip({_call(term, args)}, bound)")
    return "\n".join(lines) + "\n"


def _status_source(terminations: Sequence[TerminationTerm], names: list[str]) -> str:
    lines = ["@kernel()", f"def status_robot({_ARGS}, term_settings):"]
    for k, term in enumerate(terminations, start=1):
        keys, args = _term_arguments("DONE", term)
        names += keys
        lines += [f"    if {_call(term, args)}:", f"        return {k}"]
    lines.append("    return STATUS_RUNNING")
    return "\n".join(lines) + "\n"


def _reward_source(rewards: Sequence[RewardTerm], terminations: Sequence[TerminationTerm],
                   names: list[str], constants: dict[str, int]) -> str:
    codes = {term.name: k for k, term in enumerate(terminations, start=1)}
    lines = ["@kernel()", f"def reward_robot({_ARGS}, term_settings, status, terms):"]
    gates, summands, penalties, added = [], [], [], []
    for k, term in enumerate(rewards):
        slot = f"RT_{_upper(term.name)}"
        constants[slot] = k
        if term.kind == "bonus":
            if term.on not in codes:
                raise ValueError(f"reward term {term.name!r}: on={term.on!r} names no "
                                 f"termination term; terminations: {list(codes)}")
            lines.append(f"    terms[{slot}] = 1.0 if status == {codes[term.on]} else 0.0")
        else:
            keys, args = _term_arguments("REWARD", term)
            names += keys
            lines.append(f"    terms[{slot}] = {_call(term, args)}")
        if term.kind == "gate":
            gates.append(f"terms[{slot}]")
            continue
        weight = f"W_{_upper(term.name)}"
        names.append(weight)
        if term.kind == "sum":
            summands.append(f"term_settings[{weight}] * terms[{slot}]")
        elif term.kind == "penalty":
            penalties.append(f"(1.0 - term_settings[{weight}] * terms[{slot}])")
        elif term.kind == "cost":
            added.append(f" - term_settings[{weight}] * terms[{slot}]")
        else:
            added.append(f" + term_settings[{weight}] * terms[{slot}]")
    factors = [*gates, *([f"({' + '.join(summands)})"] if summands else []), *penalties]
    if factors:
        product = " * ".join(factors)
    else:
        product = "1.0" if not added else "0.0"
    lines.append(f"    return {product}{''.join(added)}")
    return "\n".join(lines) + "\n"


def _noise_source(task: Task) -> str:
    lines = ["@kernel()", "def task_quantity_noise(settings, quantities, noise, j):"]
    for quantity in task.QUANTITIES:
        if quantity.measured:
            name = _upper(quantity.name)
            lines.append(f"    quantities[QTY_{name}] += settings[SET_NOISE_{name}] "
                         "* next_gaussian(noise, j)")
    if len(lines) == 2:
        lines.append("    return")
    return "\n".join(lines) + "\n"


def _sources(task: Task) -> tuple[list[str], dict[str, int], TermSettingsIndex]:
    """Generated source, its named constants, and the term-settings index of a task."""
    observations = task.observation_terms()
    rewards = task.reward_terms()
    terminations = task.termination_terms()
    for kind, items in (("observation", observations), ("reward", rewards),
                        ("termination", terminations)):
        _check_unique(kind, items)
    names: list[str] = []
    constants: dict[str, int] = {}
    observe = _observe_source(observations, names, constants)
    status = _status_source(terminations, names)
    reward = _reward_source(rewards, terminations, names, constants)
    constants.update({name: k for k, name in enumerate(names)})
    constants["STATUS_NON_FINITE"] = len(terminations) + 1
    constants.update(task.slot_constants())
    constants.update(task.geometry.constants)
    cls = type(task)
    aliases = (f"task_measure = {task.geometry.measure.__name__}\n"
               f"task_derive = {(cls.DERIVE or step.nothing_derived).__name__}\n"
               f"task_remember = {(cls.REMEMBER or step.nothing_remembered).__name__}\n")
    structure = (
        cls.__qualname__, task.geometry.name,
        tuple((t.name, t.function, tuple(t.params)) for t in observations),
        tuple((t.name, t.function, t.kind, t.on, tuple(t.params)) for t in rewards),
        tuple((t.name, t.function, t.kind, tuple(t.params)) for t in terminations),
    )
    return ([_noise_source(task), aliases, observe, status, reward], constants,
            TermSettingsIndex(tuple(names), structure))


def term_settings_values(task: Task, index: TermSettingsIndex) -> np.ndarray:
    """The task's current term settings and weights as the ``term_settings`` row
    (float64). A compiled optional term whose weight is now 0 reads weight 0; a term the
    compiled step does not have raises ValueError (the terms are fixed when the env is
    made)."""
    values: dict[str, float] = {}
    active = {term.name for term in task.reward_terms()}
    for prefix, items in (("OBS", task.observation_terms()),
                          ("REWARD", task.all_reward_terms()),
                          ("DONE", task.termination_terms())):
        for term in items:
            keys, _ = _term_arguments(prefix, term)
            values.update(zip(keys, term.params.values(), strict=True))
            if isinstance(term, RewardTerm) and term.kind != "gate":
                weight = f"W_{_upper(term.name)}"
                values[weight] = term.weight
                if weight not in index.names and term.name in active:
                    raise ValueError(
                        f"reward term {term.name!r} was not part of the env when it was made "
                        f"(its weight was 0); the terms are fixed then: make a new env with "
                        f"a weight > 0")
    missing = [name for name in index.names if name not in values]
    if missing:
        raise ValueError(f"the task's terms differ from the env's compiled ones ({missing}); "
                         "make a new env instead")
    return np.array([values[name] for name in index.names], dtype=np.float64)


def _functions(task: Task) -> list[Callable]:
    cls = type(task)
    seen: dict[Callable, None] = {}
    for function in (*task.geometry.helpers, *cls.HELPERS, task.geometry.measure,
                     cls.DERIVE or step.nothing_derived,
                     cls.REMEMBER or step.nothing_remembered):
        seen.setdefault(function)
    for term in (*task.observation_terms(), *task.reward_terms(), *task.termination_terms()):
        if term.function is not None:
            seen.setdefault(term.function)
    return list(seen)


@dataclasses.dataclass(frozen=True)
class TaskKernels:
    """The compiled step of one task structure and hub-force law.

    Attributes:
        module: the kernel module (``step_batch``, ...).
        term_settings_index: the term-settings layout (:func:`term_settings_values`).
        observation_names, reward_names, termination_reasons: the task's names.
        success_codes: the status codes of its "success" terminations.
    """

    module: ModuleType
    term_settings_index: TermSettingsIndex
    observation_names: tuple[str, ...]
    reward_names: tuple[str, ...]
    termination_reasons: tuple[str, ...]
    success_codes: tuple[int, ...]


_compiled: dict[tuple, TaskKernels] = {}


def _module_inputs(task: Task) -> tuple[list[Callable | str], dict[str, int],
                                        TermSettingsIndex]:
    generated, constants, index = _sources(task)
    entry_points = [step.step_batch]
    if type(task).REWARD_FROM_QUANTITIES:
        entry_points.append(step.score_quantities)
    first = [core.rk4_step, step.clip, step.next_uniform, step.next_gaussian]
    functions: list[Callable | str] = [
        *first, *(f for f in _functions(task) if f not in first), *generated, step.measure,
        step.sense, step.delayed, *entry_points,
    ]
    return functions, {**SLOT_CONSTANTS, **constants}, index


def task_module_path(task: Task, hub_force: str) -> Path:
    """Where the task's compiled module is cached (its name hashes every input)."""
    functions, constants, _ = _module_inputs(task)
    return module_path(hub_force, functions, constants)


def task_kernels(task: Task, hub_force: str) -> TaskKernels:
    """The compiled step for ``task`` under ``hub_force`` (cached per task structure)."""
    functions, constants, index = _module_inputs(task)
    key = (index.structure, hub_force)
    if key not in _compiled:
        module = load_kernels(hub_force, functions, constants)
        terminations = task.termination_terms()
        _compiled[key] = TaskKernels(
            module, index, task.observation_names(),
            tuple(t.name for t in task.reward_terms()), task.termination_reasons(),
            tuple(k for k, t in enumerate(terminations, start=1) if t.kind == "success"))
    return _compiled[key]


__all__ = ["ObservationTerm", "RewardTerm", "TaskKernels", "TermSettingsIndex",
           "TerminationTerm", "task_kernels", "term_settings_values"]
