"""The MDP tables of a task, written from its term definitions (docstrings, README)."""

from __future__ import annotations

from diffdrive_gym.tasks.tracking.task import TrackingTask


def _first_line(function) -> str:
    return (function.__doc__ or "").strip().splitlines()[0].rstrip(".")


def observation_table(task: TrackingTask) -> str:
    """A Markdown table: index, name and unit / scale of every observation component."""
    rows = ["| index | name | unit / scale |", "|---|---|---|"]
    rows += [f"| {k} | ``{term.name}`` | {term.unit} |"
             for k, term in enumerate(task.observation_terms())]
    return "\n".join(rows)


def reward_table(task: TrackingTask) -> str:
    """A Markdown table of the reward terms: name, kind, weight and what the value is."""
    rows = ["| term | kind | weight | value in [0, 1] |", "|---|---|---|---|"]
    for term in task.reward_terms():
        rows.append(f"| ``{term.name}`` | {term.kind} | {term.weight:g} | "
                    f"{_first_line(term.function)} |")
    return "\n".join(rows)


def termination_table(task: TrackingTask) -> str:
    """A Markdown table of the ``info["termination_reason"]`` codes."""
    reasons = task.termination_reasons()
    docs = ["the episode goes on",
            *(_first_line(t.function) + "".join(f", {k} = {v:g}" for k, v in t.params.items())
              for t in task.termination_terms()),
            "the state is not finite (held at its last finite value)"]
    rows = ["| code | reason | when |", "|---|---|---|"]
    rows += [f"| {k} | ``{name}`` | {doc} |"
             for k, (name, doc) in enumerate(zip(reasons, docs, strict=True))]
    return "\n".join(rows)


def fill(docstring: str, task: TrackingTask) -> str:
    """``docstring`` with {observation_table}, {reward_table}, {termination_table} filled."""
    for name, table in (("observation_table", observation_table(task)),
                        ("reward_table", reward_table(task)),
                        ("termination_table", termination_table(task))):
        docstring = docstring.replace("{" + name + "}", table.replace("\n", "\n    "))
    return docstring
