"""The MDP docs of every registered id are written from that id's own env.

``diffdrive_gym.engine.docs`` writes each table from the task made with the id's
registered kwargs. Here the documented tables are read back (Markdown rows) and compared
with what the env made by ``gym.make(id)`` actually does: its observation names, its
compiled reward terms and the weights in its term-settings row, its termination codes,
its info keys and its settings.
"""

from __future__ import annotations

import dataclasses
import inspect
import re

import gymnasium as gym
import pytest

import diffdrive_gym  # noqa: F401 (registers the ids)
from diffdrive_gym.engine import docs
from diffdrive_gym.registration import ENVS


def table_rows(text: str, header: str) -> list[list[str]]:
    """The cells of the Markdown table whose header row starts with ``header``."""
    lines = text.splitlines()
    start = next(k for k, line in enumerate(lines) if line.strip().startswith(header))
    rows = []
    for line in lines[start + 2:]:
        line = line.strip()
        if not line.startswith("|"):
            break
        rows.append([cell.strip() for cell in line.strip("|").split("|")])
    return rows


def name(cell: str) -> str:
    return cell.strip("`")


@pytest.mark.parametrize("env_id", list(ENVS))
def test_each_ids_documented_tables_are_its_envs_definitions(env_id: str) -> None:
    env = gym.make(env_id)
    inner = env.unwrapped
    text = docs.mdp_docstring(env_id)

    observed = table_rows(text, "| key | index |") if "| key | index |" in text else \
        table_rows(text, "| index |")
    assert [name(row[-2]) for row in observed] == list(inner.observation_names)

    rewards = table_rows(text, "| term | kind | weight |")
    assert tuple(name(row[0]) for row in rewards) == inner.reward_names
    index = inner.batch.kernels.term_settings_index.names
    row = inner.batch.term_settings[0]
    for term, kind, weight, _ in rewards:
        if kind != "gate":
            assert float(weight) == pytest.approx(row[index.index(f"W_{name(term).upper()}")],
                                                  rel=1e-5), term
    low, high = docs.reward_range(inner.task)
    assert f"in [{low:g}, {high:g}] (" in text

    reasons = table_rows(text, "| code | reason |")
    assert tuple(name(row[1]) for row in reasons) == inner.termination_reasons

    _, info = env.reset(seed=0)
    keys = {name(row[0]) for row in table_rows(text, "| key | unit | what |")}
    assert keys == set(info)

    settings = table_rows(text, "| setting |")
    fields = {name(r[0]): r[1] for r in settings}
    task = inner.task
    assert set(fields) == {f.name for f in dataclasses.fields(task)}
    for field, value in fields.items():
        assert value == docs._value(getattr(task, field)), field
    episode = {name(r[0]) for r in settings if r[-2] == "yes"}
    assert episode == set(task.EPISODE_SETTINGS)


@pytest.mark.parametrize("env_id", list(ENVS))
def test_the_class_docstring_holds_each_ids_tables(env_id: str) -> None:
    inner = gym.make(env_id).unwrapped
    doc = inspect.getdoc(type(inner))
    for table in ("observation_table", "reward_table", "termination_table", "info_table"):
        assert docs.TABLES[table](inner.task) in doc, table
    assert f"``{env_id}``" in doc


def test_v1_documents_its_action_rate_term_and_v0_does_not() -> None:
    v1, v0 = docs.mdp_docstring("DiffDriveLine-v1"), docs.mdp_docstring("DiffDriveLine-v0")
    assert re.search(r"\| ``action_rate`` \| penalty \| 0.5 \|", v1)
    assert "``action_rate`` |" not in v0.split("| term | kind")[1].split("## ")[0]
