"""What a registered diffdrive-gym id is, read from the package: the one place that knows
the package's API for the env pages.

Everything the pages show comes through these calls, and only these (change them here
when the package changes):

- ``gymnasium.registry``: the ids whose entry point is in ``diffdrive_gym``, their
  ``kwargs`` and ``max_episode_steps``;
- ``gym.make(id).unwrapped``: ``task`` (the task object behind the id, with the id's
  settings), ``action_space``, ``observation_space``, ``constructor_keywords()``;
- the task: ``RESET_OPTIONS``, ``EPISODE_SETTINGS``, its dataclass fields (the settings,
  their values) and ``reward_terms()`` (kind, weight, params);
- :mod:`diffdrive_gym.engine.docs`: ``observation_table``, ``reward_table`` and
  ``termination_table`` of the task (the package's own table generator), and
  ``mdp_docstring(id)``: the env class's docstring written for that id, split at its
  ``## `` headings (the prose of each section);
- the settings' specs (``diffdrive_gym.engine.settings.spec_of``: each task setting's
  one-line doc, unit and allowed values), then the ``Args:`` / ``Attributes:`` sections
  of the env and task classes for the other arguments.

The result is plain data (:class:`EnvSpec`); :mod:`envpages` turns it into Markdown.
"""

from __future__ import annotations

import dataclasses
import inspect
import re
from typing import Any

import gymnasium as gym

import diffdrive_gym
from diffdrive_gym.engine import docs as tables
from diffdrive_gym.engine.settings import spec_of

PACKAGE = "diffdrive_gym"
OMITTED = ("settings_table", "ids_table")
"""Placeholders of the env docstring the pages write themselves (their arguments table,
their header)."""


@dataclasses.dataclass(frozen=True)
class Setting:
    """One constructor argument of an id: its value there, the class default, its doc."""

    name: str
    value: Any
    default: Any
    doc: str
    per_episode: bool
    """May change between episodes (``set_attr``); else fixed when the env is made."""
    set_by_id: bool
    """The registration gives it a value other than the default."""


@dataclasses.dataclass(frozen=True)
class EnvSpec:
    """A registered id as the docs show it."""

    env_id: str
    env_class: str
    """Dotted path of the single env class (``entry_point``)."""
    vector_class: str
    max_episode_steps: int | None
    registration_kwargs: dict[str, Any]
    action_space: str
    observation_space: str
    sections: dict[str, str]
    """The env docstring's prose: "" (the description) and each ``## `` heading."""
    observation_table: str
    reward_table: str
    termination_table: str
    reward_formula: str
    reset_options: tuple[str, ...]
    settings: tuple[Setting, ...]


def registered_ids() -> list[str]:
    """Every id that ``diffdrive_gym`` registers, in registration order."""
    return [env_id for env_id, spec in gym.registry.items()
            if _dotted(spec.entry_point).startswith(PACKAGE + ".")]


def _dotted(entry_point: Any) -> str:
    if isinstance(entry_point, str):
        return entry_point.replace(":", ".")
    return f"{entry_point.__module__}.{entry_point.__qualname__}"


def docstring_sections(doc: str) -> dict[str, str]:
    """A Markdown docstring split at its ``## Heading`` lines: heading -> text ("" for the
    text before the first heading), each dedented and stripped."""
    sections: dict[str, list[str]] = {"": []}
    current = ""
    for line in inspect.cleandoc(doc or "").splitlines():
        match = re.match(r"^##\s+(.+?)\s*$", line)
        if match:
            current = match.group(1)
            sections[current] = []
        else:
            sections[current].append(line)
    return {name: "\n".join(lines).strip() for name, lines in sections.items()}


def field_docs(*classes: type) -> dict[str, str]:
    """name -> one-paragraph doc from the Google-style ``Args:`` / ``Attributes:``
    sections of ``classes`` (an entry may name several fields: ``a, b: ...``). The first
    class that documents a name wins."""
    docs: dict[str, str] = {}
    for cls in classes:
        lines = inspect.cleandoc(cls.__doc__ or "").splitlines()
        entries: list[tuple[list[str], list[str]]] = []
        inside, indent = False, 0
        for line in lines:
            if re.match(r"^(Args|Attributes):\s*$", line.strip()) and not line.startswith(" "):
                inside, indent = True, 0
                continue
            if not inside:
                continue
            if line and not line.startswith(" "):
                inside = False
                continue
            stripped = line.strip()
            if not stripped:
                continue
            depth = len(line) - len(line.lstrip())
            match = re.match(r"^([\w*]+(?:,\s*[\w*]+)*):\s*(.*)$", stripped)
            if match and (indent == 0 or depth <= indent):
                indent = depth
                names = [name.strip().lstrip("*") for name in match.group(1).split(",")]
                entries.append((names, [match.group(2)]))
            elif entries:
                entries[-1][1].append(stripped)
        for names, text in entries:
            for name in names:
                docs.setdefault(name, " ".join(text).strip())
    return docs


def reward_formula(task: Any) -> str:
    """The reward of ``task`` written out from its terms: gates, then the weighted sum,
    then the penalties, each term with its own settings (``track(length=0.05)``)."""
    def named(term: Any) -> str:
        settings = ", ".join(f"{key}={value:g}" for key, value in term.params.items())
        return f"{term.name}({settings})" if settings else term.name

    terms = task.reward_terms()
    gates = [named(t) for t in terms if t.kind == "gate"]
    summands = [f"{t.weight:g} {named(t)}" for t in terms if t.kind == "sum"]
    penalties = [f"(1 - {t.weight:g} {named(t)})" for t in terms if t.kind == "penalty"]
    costs = [f" - {t.weight:g} {named(t)}" for t in terms if t.kind == "cost"]
    bonuses = [f" + {t.weight:g} {named(t)}[{t.on}]" for t in terms if t.kind == "bonus"]
    unknown = sorted({t.kind for t in terms} - {"gate", "sum", "penalty", "cost", "bonus"})
    if unknown:
        raise ValueError(f"reward kinds {unknown} have no formula in docs/_ext/envspec.py")
    product = [*gates, f"({' + '.join(summands)})" if summands else "1", *penalties]
    if not (gates or summands or penalties) and (costs or bonuses):
        return "reward =" + "".join(costs + bonuses)
    return "reward = " + " * ".join(product) + "".join(costs + bonuses)


def env_spec(env_id: str) -> EnvSpec:
    """The page's content for ``env_id``, read from the registered env."""
    spec = gym.spec(env_id)
    env = gym.make(env_id)
    try:
        inner = env.unwrapped
        task = inner.task
        env_cls = type(inner)
        task_cls = type(task)
        default_task = task_cls()
        signature = inspect.signature(env_cls.__init__).parameters
        docs = field_docs(env_cls, *(c for c in env_cls.__mro__ if c is not env_cls),
                          *task_cls.__mro__)
        for field in dataclasses.fields(task_cls):  # a setting's doc, declared with it
            setting_spec = spec_of(field)
            if setting_spec is not None:
                unit = f" ({setting_spec.unit})" if setting_spec.unit else ""
                docs[field.name] = f"{setting_spec.doc}{unit}; {setting_spec.allowed}"
        settings = []
        fields = {field.name for field in dataclasses.fields(task_cls)}
        for name in env_cls.constructor_keywords():
            if name in fields:
                value, default = getattr(task, name), getattr(default_task, name)
            else:
                default = signature[name].default
                value = spec.kwargs.get(name, default)
            settings.append(Setting(
                name=name, value=value, default=default, doc=docs.get(name, ""),
                per_episode=name in task.EPISODE_SETTINGS,
                set_by_id=name in spec.kwargs and value != default))
        return EnvSpec(
            env_id=env_id,
            env_class=_dotted(spec.entry_point),
            vector_class=_dotted(spec.vector_entry_point),
            max_episode_steps=spec.max_episode_steps,
            registration_kwargs=dict(spec.kwargs),
            action_space=str(inner.action_space),
            observation_space=str(inner.observation_space),
            sections=docstring_sections(tables.mdp_docstring(env_id, omit=OMITTED)),
            observation_table=tables.observation_table(task),
            reward_table=tables.reward_table(task),
            termination_table=tables.termination_table(task),
            reward_formula=reward_formula(task),
            reset_options=tuple(task.RESET_OPTIONS),
            settings=tuple(settings),
        )
    finally:
        env.close()


def version() -> str:
    """The package's version string."""
    return diffdrive_gym.__version__
