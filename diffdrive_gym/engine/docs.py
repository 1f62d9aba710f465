"""The MDP tables of a task and its registered ids, written from the definitions: the
terms (docstrings, units, weights), the quantities (info keys) and the settings (checks,
docs, episode flags). The one generator of the env docstrings, the README's and the
docs site's tables.

- :func:`observation_table`, :func:`reward_table`, :func:`termination_table`,
  :func:`info_table`, :func:`settings_table`: one table for one task instance;
- :func:`id_tables`: every table of one registered id (its task made with the id's
  kwargs), :func:`mdp_docstring`: the env class's MDP docstring for one id;
- :func:`fill`: an env class's docstring template with each ``{..._table}`` written per
  registered id (ids whose tables are equal share one).
"""

from __future__ import annotations

import dataclasses
import importlib
from collections.abc import Callable, Mapping, Sequence
from typing import Any

from diffdrive_gym.engine.settings import spec_of
from diffdrive_gym.engine.task import EnvId, Task, resolved_check, setting_fields


def _first_line(function) -> str:
    """The first paragraph of a term function's docstring, on one line."""
    paragraph = (function.__doc__ or "").strip().split("\n\n")[0]
    return " ".join(line.strip() for line in paragraph.splitlines()).rstrip(".")


def observation_table(task: Task) -> str:
    """A Markdown table: index, name and unit / scale of every observation component (and
    its Dict key, for a task with observation groups)."""
    groups = task.observation_groups()
    if groups is None:
        rows = ["| index | name | unit / scale |", "|---|---|---|"]
        rows += [f"| {k} | ``{term.name}`` | {term.unit} |"
                 for k, term in enumerate(task.observation_terms())]
        return "\n".join(rows)
    rows = ["| key | index | name | unit / scale |", "|---|---|---|---|"]
    terms = task.observation_terms()
    for key, part in groups.items():
        rows += [f"| ``{key}`` | {k} | ``{terms[part.start + k].name}`` | "
                 f"{terms[part.start + k].unit} |" for k in range(part.stop - part.start)]
    return "\n".join(rows)


def reward_range(task: Task) -> tuple[float, float]:
    """(lo, hi) of the reward, from its terms (every term's value lies in [0, 1])."""
    terms = task.reward_terms()
    product = [t for t in terms if t.kind in ("gate", "sum", "penalty")]
    lo = -sum(t.weight for t in terms if t.kind == "cost")
    hi = (1.0 if product or not any(t.kind in ("cost", "bonus") for t in terms) else 0.0)
    return lo, hi + sum(t.weight for t in terms if t.kind == "bonus")


def reward_range_text(task: Task) -> str:
    """The reward's range as the docs say it, e.g. "in [0, 1] (never negative)"."""
    lo, hi = reward_range(task)
    sign = "never negative" if lo >= 0 else "negative where the costs outweigh the rest"
    return f"in [{lo:g}, {hi:g}] ({sign})"


def reward_table(task: Task) -> str:
    """A Markdown table of the reward terms: name, kind, weight and what the value is."""
    rows = ["| term | kind | weight | value in [0, 1] |", "|---|---|---|---|"]
    for term in task.reward_terms():
        if term.kind == "bonus":
            what = f"1 in the step ``{term.on}`` ends the episode, else 0"
        else:
            what = _first_line(term.function)
        rows.append(f"| ``{term.name}`` | {term.kind} | {term.weight:g} | {what} |")
    return "\n".join(rows)


def termination_table(task: Task) -> str:
    """A Markdown table of the ``info["termination_reason"]`` codes."""
    reasons = task.termination_reasons()
    terms = task.termination_terms()
    docs = ["the episode goes on",
            *(_first_line(t.function) + "".join(f", {k} = {v:g}" for k, v in t.params.items())
              + (" (success: ``info['is_success']``)" if t.kind == "success" else "")
              for t in terms),
            "the state is not finite (held at its last finite value)"]
    rows = ["| code | reason | when |", "|---|---|---|"]
    rows += [f"| {k} | ``{name}`` | {doc} |"
             for k, (name, doc) in enumerate(zip(reasons, docs, strict=True))]
    return "\n".join(rows)


def info_table(task: Task) -> str:
    """A Markdown table of the ``info`` keys on reset and every step."""
    rows = ["| key | unit | what |", "|---|---|---|",
            "| ``pose`` | m, m, rad | (x, y, theta) of the wheel-base centre |"]
    rows += [f"| ``{q.name}`` | {q.unit} | {q.doc} |" for q in task.QUANTITIES if q.info]
    rows += ["| ``motor_constants`` | N m/A | (K1, K2) of this episode |",
             "| ``termination_reason`` | - | the code (table above), 0 while running |"]
    if any(t.kind == "success" for t in task.termination_terms()):
        rows.append("| ``is_success`` | - | True in the step a success termination fires |")
    rows += [f"| ``reward_{t.name}`` | - | the {t.name} term's value |"
             for t in task.reward_terms()]
    return "\n".join(rows)


def _value(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:g}"
    if isinstance(value, tuple) and value and all(isinstance(v, float) for v in value):
        return "(" + ", ".join(f"{v:g}" for v in value) + ")"
    if isinstance(value, tuple) and value:
        return f"{len(value)} terms"
    if hasattr(value, "items"):
        return "{" + ", ".join(f"{k}: {_value(v)}" for k, v in value.items()) + "}" \
            if len(value) else "{}"
    return repr(value)


def settings_table(task: Task, values: Mapping[str, Task] | None = None) -> str:
    """A Markdown table of every setting (constructor keyword) of the task: its value,
    unit, allowed values, whether it may change between episodes, and its doc. The task's
    own settings come first, then those every task has. ``values``: a column of values
    per name (e.g. per registered id) instead of ``task``'s."""
    columns = {"value": task} if values is None else dict(values)
    own, shared = [], []
    base = {f.name for f in dataclasses.fields(Task)}
    for field, spec in setting_fields(type(task)):
        allowed = getattr(resolved_check(type(task), spec), "allowed", "")
        cells = " | ".join(_value(getattr(t, field.name)) for t in columns.values())
        row = (f"| ``{field.name}`` | {cells} | {spec.unit} | {allowed} | "
               f"{'yes' if spec.episode else 'no'} | {spec.doc} |")
        (shared if field.name in base else own).append(row)
    header = " | ".join(f"``{name}``" if values is not None else name for name in columns)
    return "\n".join([f"| setting | {header} | unit | allowed | between episodes | what |",
                      "|---|" + "---|" * len(columns) + "---|---|---|---|", *own, *shared])


def _task_of(entry: EnvId) -> Task:
    module, stem = entry.env.split(":")
    env_class = getattr(importlib.import_module(module), f"{stem}Env")
    return env_class.task_class(**entry.kwargs)


TABLES: dict[str, Callable[[Task], str]] = {
    "reward_range": reward_range_text,
    "observation_table": observation_table, "reward_table": reward_table,
    "termination_table": termination_table, "info_table": info_table,
    "settings_table": settings_table,
}
"""The ``{name}`` placeholders an env docstring may hold, and what writes each."""


def id_tables(entry: EnvId, task: Task | None = None) -> dict[str, str]:
    """Every table of one registered id, written from its task made with the id's kwargs
    (``task``: that task, if already made)."""
    task = _task_of(entry) if task is None else task
    return {name: table(task) for name, table in TABLES.items()}


def _ids_header(entries: Sequence[EnvId]) -> str:
    return ", ".join(f"``{entry.id}``" for entry in entries) + ":"


def fill(docstring: str, entries: Sequence[EnvId], task_class: type[Task],
         omit: Sequence[str] = ()) -> str:
    """``docstring`` with each ``{..._table}`` (and ``{reward_range}``, ``{ids_table}``)
    placeholder written for every id in ``entries`` (the ids of the env class, their
    tasks made from ``task_class`` and each id's kwargs); ids with equal tables share one,
    headed by their names. Placeholders named in ``omit`` are left out."""
    tasks = [task_class(**entry.kwargs) for entry in entries]
    for name in omit:
        docstring = docstring.replace("{" + name + "}", "")
    docstring = docstring.replace("{ids_table}", ids_table(entries).replace("\n", "\n    "))
    if len(entries) > 1:  # one settings table, a column of values per id
        table = settings_table(tasks[0], {e.id: t for e, t in zip(entries, tasks, strict=True)})
        docstring = docstring.replace("{settings_table}", table.replace("\n", "\n    "))
    for name, table in TABLES.items():
        placeholder = "{" + name + "}"
        if placeholder not in docstring:
            continue
        groups: dict[str, list[EnvId]] = {}
        for entry, task in zip(entries, tasks, strict=True):
            groups.setdefault(table(task), []).append(entry)
        if len(groups) == 1 and (len(entries) <= 1 or name == "reward_range"):
            text = next(iter(groups))
        elif name == "reward_range":
            text = "; ".join(f"{body} for {', '.join(f'``{e.id}``' for e in ids)}"
                             for body, ids in groups.items())
        else:
            text = "\n\n".join(f"{_ids_header(ids)}\n\n{body}" for body, ids in groups.items())
        docstring = docstring.replace(placeholder, text.replace("\n", "\n    "))
    return docstring


def mdp_docstring(env_id: str, omit: Sequence[str] = ()) -> str:
    """The MDP docstring of one registered id: its env class's template with every table
    written for that id alone (placeholders in ``omit`` left out, e.g. ``settings_table``
    for a page that writes its own)."""
    from diffdrive_gym.registration import ENVS

    if env_id not in ENVS:
        raise ValueError(f"unknown env id {env_id!r}; registered: {list(ENVS)}")
    entry = ENVS[env_id]
    module, stem = entry.env.split(":")
    env_class = getattr(importlib.import_module(module), f"{stem}Env")
    return fill(env_class.DOC_TEMPLATE, [entry], env_class.task_class, omit)


def ids_table(entries: Sequence[EnvId]) -> str:
    """A Markdown table of registered ids: id, episode length, summary."""
    rows = ["| id | steps | what |", "|---|---|---|"]
    rows += [f"| ``{e.id}`` | {e.max_episode_steps} | {e.summary} |" for e in entries]
    return "\n".join(rows)


__all__ = ["TABLES", "fill", "id_tables", "ids_table", "info_table", "mdp_docstring",
           "observation_table", "reward_range", "reward_range_text", "reward_table",
           "settings_table", "spec_of", "termination_table"]
