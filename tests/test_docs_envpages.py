"""The env pages of the docs: one per registered id, and their tables are the env's own.

The pages are written by ``docs/_ext/envpages.py`` (the docs build runs it at start-up);
here they are written into a temporary directory, parsed back, and compared with what
``gym.make(id).unwrapped`` says, read independently of the page generator.
"""

from __future__ import annotations

import ast
import re
import sys
import warnings
from pathlib import Path

import gymnasium as gym
import pytest

import diffdrive_gym  # noqa: F401  (registers the ids)

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "docs" / "_ext"))
import envpages  # noqa: E402


def registered_ids() -> list[str]:
    """Every id whose entry point is in diffdrive_gym, straight from the registry."""
    return [env_id for env_id, spec in gym.registry.items()
            if str(spec.entry_point).startswith("diffdrive_gym")]


def make(env_id: str):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)  # "v0 is out of date"
        return gym.make(env_id)


@pytest.fixture(scope="module")
def pages(tmp_path_factory) -> dict[str, str]:
    out = tmp_path_factory.mktemp("envs")
    written = envpages.write_pages(out)
    return {env_id: path.read_text() for env_id, path in written.items()} | {
        "index": (out / "index.md").read_text()}


def section(page: str, heading: str) -> str:
    """The text of ``## heading`` up to the next ``## ``."""
    match = re.search(rf"^## {re.escape(heading)}\n(.*?)(?=^## |\Z)", page, re.M | re.S)
    assert match, f"no section {heading!r}"
    return match.group(1)


def table(text: str, first_header: str) -> list[list[str]]:
    """The rows (cells stripped, code marks removed) of the Markdown table in ``text``
    whose header row starts with ``first_header``."""
    lines = text.splitlines()
    start = next(k for k, line in enumerate(lines)
                 if line.startswith(f"| {first_header} |"))
    rows = []
    for line in lines[start + 2:]:
        if not line.startswith("|"):
            break
        cells = re.split(r"(?<!\\)\|", line.strip()[1:-1])
        rows.append([cell.strip().replace("\\|", "|") for cell in cells])
    return rows


def unquote(cell: str) -> str:
    return cell.strip("*").strip("`").strip()


def plain(value):
    """A setting's value as plain Python data (FrozenMapping -> dict, lists -> tuples)."""
    if hasattr(value, "items"):
        return {k: plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return tuple(plain(v) for v in value)
    return value


def test_every_registered_id_has_its_page_and_the_index_lists_it(pages):
    ids = registered_ids()
    assert len(ids) >= 6
    assert set(pages) - {"index"} == set(ids)
    for env_id in ids:
        assert f"[{env_id}]({env_id}.md)" in pages["index"]
        assert pages[env_id].startswith(f"# {env_id}\n")
        for heading in ("Description", "Action space", "Observation space", "Reward",
                        "Starting state", "Episode end", "Arguments", "Version history"):
            section(pages[env_id], heading)


@pytest.mark.parametrize("env_id", registered_ids())
def test_page_tables_equal_the_registered_env(pages, env_id):
    page = pages[env_id]
    env = make(env_id)
    inner = env.unwrapped
    task = inner.task

    assert f"`{inner.action_space}`" in section(page, "Action space")
    observation = section(page, "Observation space")
    assert f"`{inner.observation_space}`" in observation
    terms = task.observation_terms()
    space = inner.observation_space
    if isinstance(space, gym.spaces.Dict):  # a goal env: one table with a key column
        rows = table(observation, "key")
        assert [(unquote(r[0]), int(r[1])) for r in rows] == [
            (key, k) for key in task.observation_groups() for k in range(space[key].shape[0])]
        rows = [r[1:] for r in rows]
    else:
        rows = table(observation, "index")
        assert [int(r[0]) for r in rows] == list(range(space.shape[0]))
    assert [unquote(r[1]) for r in rows] == list(inner.observation_names)
    assert [r[2] for r in rows] == [term.unit for term in terms]

    reward = section(page, "Reward")
    rows = table(reward, "term")
    assert [unquote(r[0]) for r in rows] == list(inner.reward_names)
    assert [(r[1], float(r[2])) for r in rows] == [(t.kind, t.weight)
                                                    for t in task.reward_terms()]
    formula = " ".join(re.search(r"^```text\n(reward = .*?)^```", reward,
                                 re.M | re.S).group(1).split())
    for term in task.reward_terms():
        assert term.name in formula
        for key, value in term.params.items():
            assert f"{key}={value:g}" in formula

    rows = table(section(page, "Episode end"), "code")
    assert [int(r[0]) for r in rows] == list(range(len(inner.termination_reasons)))
    assert [unquote(r[1]) for r in rows] == list(inner.termination_reasons)
    assert f"Truncated after {env.spec.max_episode_steps} steps" in section(page,
                                                                           "Episode end")

    rows = table(section(page, "Arguments"), "argument")
    assert [unquote(r[0]) for r in rows] == list(inner.constructor_keywords())
    fields = set(task.__dataclass_fields__)
    for row in rows:
        name, shown = unquote(row[0]), ast.literal_eval(unquote(row[1]))
        expected = getattr(task, name) if name in fields else env.spec.kwargs.get(name)
        if name not in fields and name not in env.spec.kwargs:
            continue  # constructor defaults (params, hub_force, ...): the class's own
        assert plain(shown) == plain(expected), name
        assert (row[1].startswith("**")) == (name in env.spec.kwargs), name
    for name, value in env.spec.kwargs.items():
        assert plain(getattr(task, name)) == plain(value)


def test_line_v1_shows_its_action_rate_term(pages):
    """The class docstring's tables come from the class defaults (no action-rate term);
    the page comes from the registered env."""
    rows = table(section(pages["DiffDriveLine-v1"], "Reward"), "term")
    assert ["action_rate", "penalty", "0.5"] in [[unquote(r[0]), r[1], r[2]] for r in rows]
    rows = table(section(pages["DiffDriveLine-v0"], "Reward"), "term")
    assert "action_rate" not in [unquote(r[0]) for r in rows]


def test_pages_are_rewritten_only_when_they_change_and_stale_ones_go(tmp_path):
    envpages.write_pages(tmp_path)
    page = tmp_path / "DiffDriveLine-v0.md"
    stale = tmp_path / "Gone-v9.md"
    stale.write_text("# Gone-v9\n")
    before = page.stat().st_mtime_ns
    envpages.write_pages(tmp_path)
    assert page.stat().st_mtime_ns == before  # Sphinx then sees nothing to re-read
    assert not stale.exists()


def test_format_value_round_trips():
    for value in (0.05, 1.5707963267948966, (0.9, 1.1), {"m_b": (40.0, 60.0)}, None,
                  "wheel", 0, (1,), ()):
        assert plain(ast.literal_eval(envpages.format_value(value))) == plain(value)
