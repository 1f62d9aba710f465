"""Sphinx extension: attribute and data docstrings stay prose.

napoleon reads an attribute's docstring as Google's ``type: description`` when its first
line has a colon, so "The v1 tasks' action-rate penalty weight: a policy ..." would become
a type named "The v1 tasks' ..." (and a broken reference under ``nitpicky``). This code
base writes those docstrings as sentences, never with a leading type, so the original
lines are put back after napoleon for data, attributes and properties.
"""

from __future__ import annotations

from typing import Any

KINDS = ("attribute", "data", "property")
_KEY = "_plain_attribute_lines"


def _keep(app: Any, what: str, name: str, obj: Any, options: Any, lines: list[str]) -> None:
    if what in KINDS:
        setattr(app.env, _KEY, {**getattr(app.env, _KEY, {}), name: list(lines)})


def _restore(app: Any, what: str, name: str, obj: Any, options: Any,
             lines: list[str]) -> None:
    kept = getattr(app.env, _KEY, {}).pop(name, None)
    if what in KINDS and kept is not None:
        lines[:] = kept


def setup(app: Any) -> dict[str, Any]:
    app.setup_extension("sphinx.ext.napoleon")
    app.connect("autodoc-process-docstring", _keep, priority=100)
    app.connect("autodoc-process-docstring", _restore, priority=900)
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
