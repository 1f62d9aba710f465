"""Sphinx extension: the code's layout, listed from the code.

``{package-layout} DIR [DIR ...]`` walks each directory of the repository (``.py`` files,
and ``.sh`` / ``.yml`` files beside them) and writes one line per file: its path and the
first line of its module docstring (or of its leading comment). The layout page
therefore lists exactly the files that exist, described in their own words.
"""

from __future__ import annotations

import ast
from pathlib import Path
from typing import Any

from docutils import nodes
from docutils.parsers.rst import Directive

ROOT = Path(__file__).resolve().parents[2]
SUFFIXES = (".py", ".sh", ".yml")


def describe(path: Path) -> str:
    """The first line of a module docstring, or of a script's leading comment."""
    text = path.read_text()
    if path.suffix == ".py":
        doc = ast.get_docstring(ast.parse(text)) or ""
        first = doc.strip().splitlines()[0] if doc.strip() else ""
    else:
        comments = [line.lstrip("# ").strip() for line in text.splitlines()
                    if line.startswith("#") and not line.startswith("#!")]
        first = comments[0] if comments else ""
    return first.replace("``", "")


def files(directory: str) -> list[Path]:
    """The files of ``directory`` (relative to the repository) that the layout lists."""
    base = ROOT / directory
    return sorted(p for p in base.rglob("*") if p.suffix in SUFFIXES and p.is_file()
                  and "__pycache__" not in p.parts and not p.name.startswith("."))


def layout(directories: list[str]) -> str:
    """The listing, one ``path  description`` line per file."""
    rows = [(str(p.relative_to(ROOT)), describe(p)) for d in directories for p in files(d)]
    width = max(len(path) for path, _ in rows) + 2
    return "\n".join(f"{path:<{width}}{doc}".rstrip() for path, doc in rows)


class PackageLayout(Directive):
    required_arguments = 1
    optional_arguments = 20

    def run(self) -> list[nodes.Node]:
        env = self.state.document.settings.env
        for directory in self.arguments:
            for path in files(directory):
                env.note_dependency(str(path))
        text = layout(self.arguments)
        block = nodes.literal_block(text, text)
        block["language"] = "text"
        return [block]


def setup(app: Any) -> dict[str, Any]:
    app.add_directive("package-layout", PackageLayout)
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
