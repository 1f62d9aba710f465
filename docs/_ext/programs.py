"""Sphinx extension: the ``diffdrive-zoo`` programs' command lines, from the programs.

- ``{program-usage} NAME``: the output of ``diffdrive-zoo NAME --help`` (run in-process
  through ``diffdrive_zoo.__main__.main``, the console script's own dispatch), as a
  literal block, so the documented options are the program's options.
- ``{program-list}``: a table of ``diffdrive_zoo.PROGRAMS`` with each module's first
  docstring line.
"""

from __future__ import annotations

import contextlib
import importlib
import io
import os
from typing import Any

from docutils import nodes
from docutils.parsers.rst import Directive
from sphinx.util import logging

logger = logging.getLogger(__name__)


def usage(name: str) -> str:
    """``diffdrive-zoo NAME --help``'s text (80 columns)."""
    from diffdrive_zoo.__main__ import main

    out = io.StringIO()
    columns = os.environ.get("COLUMNS")
    os.environ["COLUMNS"] = "88"
    try:
        with contextlib.redirect_stdout(out):
            try:
                code = main([name, "--help"])
            except SystemExit as stop:  # argparse's --help exits 0
                code = stop.code
    finally:
        if columns is None:
            os.environ.pop("COLUMNS", None)
        else:
            os.environ["COLUMNS"] = columns
    if code not in (0, None):
        raise RuntimeError(f"diffdrive-zoo {name} --help exited {code}")
    return out.getvalue().rstrip()


class ProgramUsage(Directive):
    required_arguments = 1

    def run(self) -> list[nodes.Node]:
        name = self.arguments[0]
        try:
            text = usage(name)
        except Exception as error:
            logger.warning("diffdrive-zoo %s --help failed: %s", name, error,
                           location=(self.state.document.settings.env.docname, self.lineno))
            return []
        block = nodes.literal_block(text, text)
        block["language"] = "text"
        return [block]


class ProgramList(Directive):
    def run(self) -> list[nodes.Node]:
        from diffdrive_zoo import PROGRAMS

        table = nodes.table()
        group = nodes.tgroup(cols=2)
        table += group
        group += nodes.colspec(colwidth=30)
        group += nodes.colspec(colwidth=70)
        head = nodes.thead()
        group += head
        body = nodes.tbody()
        group += body

        def row(*cells: nodes.Node) -> nodes.row:
            line = nodes.row()
            for cell in cells:
                entry = nodes.entry()
                entry += cell
                line += entry
            return line

        head += row(nodes.paragraph(text="program"), nodes.paragraph(text="what it does"))
        for name, module in PROGRAMS.items():
            doc = (importlib.import_module(module).__doc__ or "").strip().splitlines()
            command = nodes.paragraph()
            command += nodes.literal(text=f"diffdrive-zoo {name}")
            body += row(command, nodes.paragraph(text=doc[0] if doc else ""))
        return [table]


def setup(app: Any) -> dict[str, Any]:
    app.add_directive("program-usage", ProgramUsage)
    app.add_directive("program-list", ProgramList)
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
