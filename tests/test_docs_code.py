"""Every code block of the README and the docs runs, or names commands that exist.

- ```` ```python ```` blocks are executed, page by page in order in one namespace (a
  page's later blocks may use its earlier ones), in a fresh process per page;
- ```` ```bash ```` blocks are shell commands: each command must name a program, script,
  nox session, extra or file that exists, and each ``--option`` must be one the program's
  own ``--help`` lists (the Ray and cluster commands cannot run here; they are checked
  this way, and ``EXTERNAL`` lists the outside programs allowed without a check);
- ```` ```{code-cell} ```` cells of the tutorials are executed by the docs build (myst-nb,
  ``nb_execution_mode`` "force", a failing cell fails the build): this file checks that
  the build is configured so;
- any other fence language fails, so a new kind of block gets a check here first.
"""

from __future__ import annotations

import ast
import os
import re
import shlex
import subprocess
import sys
from functools import cache
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
GENERATED = (DOCS / "_build", DOCS / "envs")  # build products, written from the code
CHECKED_LANGUAGES = {"python", "bash", "text", "yaml"}
EXTERNAL = {"ray", "ssh", "scp", "cc", "export", "ruff", "."}
"""Programs outside the project that bash blocks may call unchecked (Ray's CLI, the
shell's own, the C compiler, ruff from the dev extra)."""
SHELL_ENV = {**os.environ, "OMP_NUM_THREADS": "1", "MPLBACKEND": "Agg",
             "SDL_VIDEODRIVER": "dummy", "SDL_AUDIODRIVER": "dummy"}


def pages() -> list[Path]:
    found = [ROOT / "README.md"]
    for path in sorted(DOCS.rglob("*.md")):
        if not any(parent in path.parents for parent in GENERATED):
            found.append(path)
    return found


FENCE = re.compile(r"^(?P<fence>```+)(?P<info>[^\n`]*)\n(?P<body>.*?)^(?P=fence)\s*$",
                   re.M | re.S)


def blocks(path: Path) -> list[tuple[str, str]]:
    """(info string, body) of every fenced block of a page, outermost fences only."""
    return [(m.group("info").strip(), m.group("body")) for m in FENCE.finditer(path.read_text())]


def rel(path: Path) -> str:
    return str(path.relative_to(ROOT))


PYTHON_PAGES = [p for p in pages() if any(info == "python" for info, _ in blocks(p))]
BASH_PAGES = [p for p in pages() if any(info == "bash" for info, _ in blocks(p))]


def test_every_block_has_a_checked_kind():
    for path in pages():
        for info, _ in blocks(path):
            if info.startswith("{"):
                continue  # a MyST directive (code-cell, toctree, include, ...)
            assert info in CHECKED_LANGUAGES, f"{rel(path)}: a ```{info} block has no check"
    assert len(PYTHON_PAGES) >= 5 and len(BASH_PAGES) >= 5


@pytest.mark.parametrize("path", PYTHON_PAGES, ids=rel)
def test_python_blocks_run(path):
    code = "\n\n".join(body for info, body in blocks(path) if info == "python")
    result = subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=SHELL_ENV,
                            capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, f"{rel(path)}:\n{result.stderr[-3000:]}"


def test_tutorials_are_executed_by_the_docs_build():
    conf = (DOCS / "conf.py").read_text()
    assert re.search(r'^nb_execution_mode = os\.environ\.get\("DIFFDRIVE_DOCS_EXECUTE", '
                     r'"force"\)$', conf, re.M)
    assert re.search(r"^nb_execution_raise_on_error = True$", conf, re.M)
    assert re.search(r"^nb_execution_excludepatterns: list\[str\] = \[\]$", conf, re.M)
    cells = {p.name for p in (DOCS / "tutorials").glob("*.md")
             if any(info.startswith("{code-cell}") for info, _ in blocks(p))}
    assert {"post.md", "classical.md", "ppo.md", "real_robot.md", "deploy.md",
            "extend.md"} <= cells


# Shell commands ------------------------------------------------------------------------

@cache
def help_text(*command: str) -> str:
    """``command --help``'s output (the program's own option list)."""
    result = subprocess.run([*command, "--help"], cwd=ROOT, env=SHELL_ENV,
                            capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, f"{' '.join(command)} --help failed:\n{result.stderr[-2000:]}"
    return result.stdout


@cache
def nox_sessions() -> set[str]:
    tree = ast.parse((ROOT / "noxfile.py").read_text())
    return {node.name for node in tree.body if isinstance(node, ast.FunctionDef)
            and any("nox.session" in ast.unparse(d) for d in node.decorator_list)}


@cache
def extras() -> set[str]:
    """The extras of pyproject.toml (its optional-dependencies table's keys)."""
    text = (ROOT / "pyproject.toml").read_text()
    table = text.split("[project.optional-dependencies]", 1)[1].split("\n[", 1)[0]
    return set(re.findall(r"^([A-Za-z][\w-]*) = \[", table, re.M))


def check_options(words: list[str], usage: str, where: str) -> None:
    for word in words:
        if word.startswith("--"):
            option = word.split("=", 1)[0]
            assert re.search(rf"(?<![\w-]){re.escape(option)}(?![\w-])", usage), \
                f"{where}: {option} is not an option of the program"
        elif word.endswith((".yml", ".yaml")):
            assert (ROOT / word).is_file(), f"{where}: {word} does not exist"


def check_command(words: list[str], where: str) -> None:
    program, args = words[0], words[1:]
    if program in EXTERNAL:
        return
    if program == "bash":
        assert (ROOT / args[0]).is_file(), f"{where}: {args[0]} does not exist"
    elif program == "diffdrive-zoo":
        from diffdrive_zoo import PROGRAMS

        assert args[0] in PROGRAMS, f"{where}: no program {args[0]!r}"
        check_options(args[1:], help_text(sys.executable, "-m", "diffdrive_zoo", args[0]),
                      where)
    elif program == "nox":
        session = args[args.index("-s") + 1]
        assert session in nox_sessions(), f"{where}: no nox session {session!r}"
    elif program == "python" and args[0].startswith("scripts/"):
        assert (ROOT / args[0]).is_file(), f"{where}: {args[0]} does not exist"
        check_options(args[1:], help_text(sys.executable, args[0]), where)
    elif program == "python" and args[:2] == ["-m", "pip"]:
        for word in args:
            for extra in re.findall(r"\[([\w,-]+)\]", word):
                assert set(extra.split(",")) <= extras(), f"{where}: no extra {extra!r}"
    elif program == "python" and args[0] == "-m":
        module = args[1]
        if module in ("pytest", "sphinx"):
            assert (ROOT / ("tests" if module == "pytest" else "docs")).is_dir()
            return
        check_options(args[2:], help_text(sys.executable, "-m", module), where)
    else:
        raise AssertionError(f"{where}: no check for the command {' '.join(words)!r}")


def commands(body: str) -> list[list[str]]:
    """The commands of a bash block: one per line (no continuations), split at ``&&``;
    comments dropped."""
    found = []
    for line in body.splitlines():
        line = line.split(" #", 1)[0].strip()
        if not line or line.startswith("#"):
            continue
        for part in line.split("&&"):
            found.append(shlex.split(part.strip()))
    return found


@pytest.mark.parametrize("path", BASH_PAGES, ids=rel)
def test_bash_blocks_name_commands_that_exist(path):
    n = 0
    for info, body in blocks(path):
        if info != "bash":
            continue
        assert "\\\n" not in body, f"{rel(path)}: one command per line (no continuations)"
        for words in commands(body):
            check_command(words, f"{rel(path)}: {' '.join(words)}")
            n += 1
    assert n > 0


def test_every_module_has_a_first_docstring_line_for_the_layout_page():
    sys.path.insert(0, str(DOCS / "_ext"))
    import layout

    for directory in ("diffdrive_gym", "agents", "diffdrive_zoo", "scripts"):
        for path in layout.files(directory):
            if path.name != "__init__.py" or path.stat().st_size:
                assert layout.describe(path), f"{rel(path)} has no docstring or comment"
