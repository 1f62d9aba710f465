"""Sphinx extension: the docstrings' plain-text notation survives reStructuredText.

The code's docstrings are written for ``help()`` and the source: small Markdown tables
(``| gain | default | unit |``) and absolute values as ``|x|``. autodoc parses docstrings
as reStructuredText, where the first would be line blocks and the second substitution
references. So each block of lines starting with ``|`` whose second line is a ``|---|``
separator becomes a ``list-table`` with one header row, and every other ``|`` outside
inline literals is escaped.
"""

from __future__ import annotations

import re
from typing import Any

_SEPARATOR = re.compile(r"^\|(\s*:?-+:?\s*\|)+\s*$")


def _cells(line: str) -> list[str]:
    inner = line.strip()[1:-1] if line.strip().endswith("|") else line.strip()[1:]
    return [cell.strip().replace("\\|", "|") for cell in re.split(r"(?<!\\)\|", inner)]


def convert(lines: list[str]) -> list[str]:
    """``lines`` with every Markdown table replaced by a list-table."""
    out: list[str] = []
    k = 0
    while k < len(lines):
        line = lines[k]
        indent = line[:len(line) - len(line.lstrip())]
        if (line.lstrip().startswith("|") and k + 1 < len(lines)
                and _SEPARATOR.match(lines[k + 1].strip())):
            rows = [_cells(line)]
            k += 2
            while k < len(lines) and lines[k].lstrip().startswith("|"):
                rows.append(_cells(lines[k]))
                k += 1
            out += [f"{indent}.. list-table::", f"{indent}   :header-rows: 1", ""]
            for row in rows:
                for j, cell in enumerate(row):
                    out.append(f"{indent}   {'* -' if j == 0 else '  -'} {cell or ' '}")
            out.append("")
            continue
        out.append(line)
        k += 1
    return out


def escape_bars(line: str) -> str:
    """``line`` with each bar outside inline literals escaped (no substitutions)."""
    parts = line.split("``")
    return "``".join(part if k % 2 else re.sub(r"(?<!\\)\|", r"\\|", part)
                     for k, part in enumerate(parts))


def _tables(app: Any, what: str, name: str, obj: Any, options: Any, lines: list[str]) -> None:
    if any(line.lstrip().startswith("|") for line in lines):
        lines[:] = convert(lines)


def _bars(app: Any, what: str, name: str, obj: Any, options: Any, lines: list[str]) -> None:
    lines[:] = [escape_bars(line) for line in lines]


def setup(app: Any) -> dict[str, Any]:
    app.connect("autodoc-process-docstring", _tables, priority=200)  # before napoleon
    app.connect("autodoc-process-docstring", _bars, priority=950)  # after every other
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
