"""Sphinx extension: one page per registered id, written from the registered env.

At ``builder-inited`` (before Sphinx reads the sources) it writes ``docs/envs/<id>.md``
for every id ``diffdrive_gym`` registers, and ``docs/envs/index.md`` with the table of
ids, in Gymnasium's env-page format: description, action space, observation space,
reward, starting state, episode end, arguments, version history. What a page says comes
from :mod:`envspec` (the registered env, its task and the package's table generator);
nothing here knows a task. The files are build products (``.gitignore``): never edit them.

It also replaces the env classes' Markdown MDP docstrings in the API reference by a
pointer to their pages (autodoc reads docstrings as reStructuredText).

``tests/test_docs_envpages.py`` checks the pages against the envs.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import envspec

OUT_DIR = "envs"
SECTIONS_WITH_TABLES = ("Observation space", "Reward", "Episode end")


def format_value(value: Any) -> str:
    """A Python literal for a setting's value (``ast.literal_eval`` reads it back):
    floats as short as they round-trip, mappings as dicts, sequences as tuples."""
    if isinstance(value, bool) or value is None:
        return repr(value)
    if isinstance(value, float):
        short = f"{value:g}"
        return short if math.isfinite(value) and float(short) == value else repr(value)
    if isinstance(value, Mapping):
        return "{" + ", ".join(f"{k!r}: {format_value(v)}" for k, v in value.items()) + "}"
    if isinstance(value, (tuple, list)):
        items = [format_value(v) for v in value]
        return "(" + ", ".join(items) + ("," if len(items) == 1 else "") + ")"
    if isinstance(value, (int, str)):
        return repr(value)
    return repr(value)


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def _code(text: str) -> str:
    fence = "``" if "`" in text else "`"
    pad = " " if "`" in text else ""
    return f"{fence}{pad}{text}{pad}{fence}"


def replace_tables(prose: str, table: str) -> str:
    """``prose`` with its (first) Markdown table replaced by ``table``, or ``table``
    appended when it has none: a docstring's tables were filled from class defaults, the
    page's come from the registered env."""
    lines, out, done = prose.splitlines(), [], False
    k = 0
    while k < len(lines):
        if lines[k].lstrip().startswith("|") and not done:
            while k < len(lines) and lines[k].lstrip().startswith("|"):
                k += 1
            out.extend(["", table, ""])
            done = True
            continue
        out.append(lines[k])
        k += 1
    if not done:
        out.extend(["", table])
    return "\n".join(out).strip()


def _myst(text: str) -> str:
    """Docstring prose as MyST: reST roles (``:class:`x```) become MyST roles."""
    import re

    return re.sub(r"(?<![\w`]):(\w+(?::\w+)?):`", r"{\1}`", text)


def settings_table(spec: envspec.EnvSpec) -> str:
    rows = ["| argument | value in this id | default | between episodes | what it is |",
            "|---|---|---|---|---|"]
    for s in spec.settings:
        value = _code(format_value(s.value))
        if s.set_by_id:
            value = f"**{value}**"
        rows.append(f"| `{s.name}` | {_cell(value)} | {_cell(_code(format_value(s.default)))} "
                    f"| {'yes' if s.per_episode else 'no'} | {_cell(_myst(s.doc))} |")
    return "\n".join(rows)


def page(spec: envspec.EnvSpec) -> str:
    """The Markdown page of one id."""
    sections = dict(spec.sections)
    env_class = spec.env_class
    lines = [
        f"# {spec.env_id}",
        "",
        "```{list-table}",
        ":widths: 25 75",
        "",
        "* - Action space",
        f"  - `{spec.action_space}`",
        "* - Observation space",
        f"  - `{spec.observation_space}`",
        "* - Make",
        f"  - `gymnasium.make(\"{spec.env_id}\")`",
        "* - Vector env",
        f"  - `gymnasium.make_vec(\"{spec.env_id}\", num_envs=1024)` (natively batched)",
        "* - Episode length",
        f"  - {spec.max_episode_steps} steps (`max_episode_steps`)",
        "* - Env class",
        f"  - {{py:class}}`{env_class}` (vector: {{py:class}}`{spec.vector_class}`)",
        "```",
        "",
        "```{note}",
        "This page is written by the docs build from the registered env "
        f"(`gymnasium.make(\"{spec.env_id}\").unwrapped.task`), not by hand.",
        "```",
        "",
        "## Description",
        "",
        _myst(sections.pop("", "")),
        "",
    ]
    if spec.registration_kwargs:
        lines += [f"`{spec.env_id}` is {{py:class}}`{env_class}` made with these arguments "
                  "(the registration's `kwargs`; any of them can be overridden in "
                  "`gymnasium.make`):", ""]
        lines += [f"- `{name}={format_value(value)}`"
                  for name, value in spec.registration_kwargs.items()]
        lines.append("")
    else:
        lines += [f"`{spec.env_id}` is {{py:class}}`{env_class}` with its defaults.", ""]

    lines += ["## Action space", "", f"`{spec.action_space}`.", ""]
    if "Action space" in sections:
        lines += [_myst(sections.pop("Action space")), ""]

    lines += ["## Observation space", "", f"`{spec.observation_space}`.", "",
              replace_tables(_myst(sections.pop("Observation space", "")),
                             spec.observation_table), ""]

    lines += ["## Reward", "",
              replace_tables(_myst(sections.pop("Reward", "")), spec.reward_table), "",
              f"For `{spec.env_id}`, written out from its terms (each with its own settings):",
              "", "```text", spec.reward_formula.replace(" * ", "\n       * "), "```", ""]

    lines += ["## Starting state", ""]
    if "Starting state" in sections:
        lines += [_myst(sections.pop("Starting state")), ""]
    lines += ["This id's values of the settings named here are in [Arguments](#arguments) "
              "below. Reset options (`env.reset(options={...})`): "
              + ", ".join(f"`{name}`" for name in spec.reset_options) + ".", ""]

    episode_end = replace_tables(_myst(sections.pop("Episode end", "")),
                                 spec.termination_table)
    lines += ["## Episode end", "", episode_end, ""]
    if "Truncated after" not in episode_end:
        lines += [f"Truncated after {spec.max_episode_steps} steps (the registration's "
                  "`max_episode_steps`).", ""]

    history = sections.pop("Version history", "")
    arguments_prose = sections.pop("Arguments", "")
    for name, text in sections.items():  # the class's other sections (Info, Path, ...)
        lines += [f"## {name}", "", _myst(text), ""]

    lines += ["## Arguments", "",
              "Every argument of `gymnasium.make` for this id, with this id's value (in "
              "bold where the registration sets it), the class default, and whether it may "
              "change between episodes (`env.set_wrapper_attr`, `set_attr` on vector "
              "envs):", "", settings_table(spec), ""]
    if arguments_prose:
        lines += [_myst(arguments_prose), ""]

    lines += ["## Version history", "", _myst(history) or "- The first version.", ""]
    return "\n".join(lines)


def index_page(specs: list[envspec.EnvSpec]) -> str:
    """The table of ids."""
    lines = [
        "# Environments",
        "",
        "Every id that `import diffdrive_gym` registers, read from `gymnasium.registry` "
        "when the docs are built; each page is written from that registered env.",
        "",
        "| id | env class | observation | reward terms | set by the id |",
        "|---|---|---|---|---|",
    ]
    for spec in specs:
        terms = ", ".join(f"`{row.split('|')[1].strip().strip('`')}`"
                          for row in spec.reward_table.splitlines()[2:])
        kwargs = ", ".join(f"`{name}`" for name in spec.registration_kwargs) or "-"
        lines.append(f"| [{spec.env_id}]({spec.env_id}.md) | "
                     f"`{spec.env_class.rsplit('.', 1)[1]}` | `{spec.observation_space}` | "
                     f"{terms} | {kwargs} |")
    lines += ["", "```{toctree}", ":hidden:", "", *(spec.env_id for spec in specs), "```", ""]
    return "\n".join(lines)


def _write_if_changed(path: Path, text: str) -> None:
    if not path.exists() or path.read_text() != text:
        path.write_text(text)


def write_pages(out: Path) -> dict[str, Path]:
    """Write ``index.md`` and one ``<id>.md`` per registered id into ``out``; remove pages
    of ids no longer registered. Returns id -> page path."""
    out.mkdir(parents=True, exist_ok=True)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)  # "v0 is out of date"
        specs = [envspec.env_spec(env_id) for env_id in envspec.registered_ids()]
    pages = {spec.env_id: out / f"{spec.env_id}.md" for spec in specs}
    for spec in specs:
        _write_if_changed(pages[spec.env_id], page(spec))
    _write_if_changed(out / "index.md", index_page(specs))
    for stale in out.glob("*.md"):
        if stale.name != "index.md" and stale not in pages.values():
            stale.unlink()
    return pages


def _builder_inited(app: Any) -> None:
    write_pages(Path(app.srcdir) / OUT_DIR)


def _env_classes() -> dict[str, list[str]]:
    classes: dict[str, list[str]] = {}
    for env_id in envspec.registered_ids():
        spec = envspec.gym.spec(env_id)
        classes.setdefault(envspec._dotted(spec.entry_point), []).append(env_id)
    return classes


def _process_docstring(app: Any, what: str, name: str, obj: Any, options: Any,
                       lines: list[str]) -> None:
    """An env class's Markdown MDP docstring -> links to the pages of its ids."""
    if what != "class":
        return
    ids = _env_classes().get(name)
    if not ids or not any(line.startswith("## ") for line in lines):
        return
    first = lines[0] if lines else ""
    links = ", ".join(f":doc:`/{OUT_DIR}/{env_id}`" for env_id in ids)
    lines[:] = [first, "", f"The MDP (spaces, reward, episode end, arguments) of each id is "
                f"on its page: {links}.", ""]


def setup(app: Any) -> dict[str, Any]:
    app.connect("builder-inited", _builder_inited)
    app.connect("autodoc-process-docstring", _process_docstring)
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
