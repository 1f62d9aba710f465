"""Run the evaluation programs and stamp their outputs for the docs' results page.

    python -m diffdrive_zoo results --out docs/results/data            # every result
    python -m diffdrive_zoo results --only line path --out docs/results/data
    python -m diffdrive_zoo results --only line --ppo-model runs/ppo/model.zip --out DIR

Each result is one program run in this process with its own arguments (``RESULTS``):
``line`` (``evaluate``, the line evaluation set), ``robustness`` (the seven conditions),
``path`` (the path evaluation set and its shape check), ``parking`` (the goal set of
the parking task) and ``post`` (``reproduce-post``, the post's figures).
Its files (tables as Markdown and JSON, plots) go to ``OUT/<name>/`` with ``stamp.json``
and ``stamp.md``: the exact command, the revision (``git rev-parse HEAD``, and whether the
package's code had local changes), the date, the wall time, the package versions and the machine
(``platform``, the CPU model, the number of cores, the load average). A result is written
into a temporary directory beside its target and moved in only when complete, so a
failed or interrupted run leaves the previous result as it was. The docs build includes
the committed files; it never runs this.
"""

from __future__ import annotations

import argparse
import contextlib
import datetime
import importlib
import io
import json
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from importlib import metadata
from pathlib import Path
from typing import Any

from diffdrive_gym.cache import write_atomically

RESULTS: dict[str, tuple[str, list[str]]] = {
    "line": ("evaluate", ["--task", "line"]),
    "robustness": ("robustness", ["--gif"]),
    "path": ("evaluate", ["--task", "path"]),
    "parking": ("evaluate", ["--task", "parking"]),
    "post": ("reproduce-post", []),
}
"""Result name -> (``diffdrive-zoo`` program, its arguments besides ``--out``)."""
PPO_RESULTS = ("line", "robustness")
"""The results that take ``--ppo-model``."""
PACKAGES = ("diffdrive-gym", "gymnasium", "numpy", "numba", "stable-baselines3", "torch")


CODE = ("diffdrive_gym", "agents", "diffdrive_zoo")
"""The directories whose code decides the numbers (docs and tests do not)."""


def revision(root: Path | None = None) -> dict[str, Any]:
    """The git revision of ``root`` (default: this package's repository): the commit and
    whether the code (``CODE``) differs from it; ``{"commit": None}`` outside git."""
    root = root or Path(__file__).resolve().parents[1]
    try:
        commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, check=True,
                                capture_output=True, text=True).stdout.strip()
        changes = subprocess.run(["git", "status", "--porcelain", "--", *CODE],
                                 cwd=root, check=True, capture_output=True,
                                 text=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return {"commit": None, "modified": None}
    return {"commit": commit, "modified": bool(changes)}


def cpu_model() -> str:
    """The CPU's model name (``/proc/cpuinfo``; ``platform.processor()`` elsewhere)."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.lower().startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def machine() -> dict[str, Any]:
    """What ran the result: platform, CPU model, cores, load average, Python."""
    load = os.getloadavg() if hasattr(os, "getloadavg") else None
    return {"platform": platform.platform(), "cpu": cpu_model(), "cores": os.cpu_count(),
            "load_average_1min": round(load[0], 2) if load else None,
            "python": platform.python_version()}


def versions() -> dict[str, str | None]:
    """Installed versions of the packages that decide the numbers."""
    found: dict[str, str | None] = {}
    for name in PACKAGES:
        try:
            found[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            found[name] = None
    return found


def stamp_markdown(stamp: dict[str, Any]) -> str:
    """The stamp as the Markdown lines the results page shows above each result."""
    rev = stamp["revision"]
    commit = (rev["commit"] or "unknown")[:12] + (" (with local changes)" if rev["modified"]
                                                    else "")
    host = stamp["machine"]
    return "\n".join([
        f"- command: `{stamp['command']}`",
        f"- revision: `{commit}`, {stamp['date']}, {stamp['wall_time_s']:.0f} s",
        f"- machine: {host['cores']} cores, {host['cpu']}, {host['platform']}, Python "
        f"{host['python']}, 1-min load {host['load_average_1min']} at the start",
        "- versions: " + ", ".join(f"{k} {v}" for k, v in stamp["versions"].items() if v),
    ]) + "\n"


def run_program(program: str, argv: list[str]) -> tuple[int, str]:
    """Run ``diffdrive-zoo PROGRAM ARGV`` in this process: (exit code, its stdout)."""
    from diffdrive_zoo import PROGRAMS

    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        code = int(importlib.import_module(PROGRAMS[program]).main(argv) or 0)
    return code, out.getvalue()


def produce(name: str, out: Path, ppo_model: str | None = None,
            runner: Callable[[str, list[str]], tuple[int, str]] = run_program) -> Path:
    """Run result ``name`` into ``out/name`` (replacing it only once complete), stamped."""
    if name not in RESULTS:
        raise ValueError(f"unknown result {name!r}; results: {list(RESULTS)}")
    program, argv = RESULTS[name]
    argv = [*argv, *(["--ppo-model", str(ppo_model)] if ppo_model and name in PPO_RESULTS
                     else [])]
    target = out / name
    out.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(dir=out, prefix=f".{name}-"))
    try:
        started, code_revision = time.time(), revision()  # what ran, taken before it ran
        date = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
        host = machine()
        code, printed = runner(program, [*argv, "--out", str(staging)])
        if code != 0:
            raise RuntimeError(f"diffdrive-zoo {program} exited {code}")
        stamp = {
            "command": " ".join(["diffdrive-zoo", program, *argv, "--out", "DIR"]),
            "revision": code_revision,
            "date": date,
            "wall_time_s": round(time.time() - started, 1),
            "machine": host,
            "versions": versions(),
        }
        write_atomically(staging / "stdout.txt", printed)
        write_atomically(staging / "stamp.json", json.dumps(stamp, indent=2) + "\n")
        write_atomically(staging / "stamp.md", stamp_markdown(stamp))
        if target.exists():
            old = Path(tempfile.mkdtemp(dir=out, prefix=f".{name}-old-"))
            os.replace(target, old / name)
            os.replace(staging, target)
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.replace(staging, target)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    return target


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", nargs="+", choices=list(RESULTS), default=list(RESULTS),
                        help="which results to run (default: all)")
    parser.add_argument("--out", type=Path, default=Path("docs/results/data"))
    parser.add_argument("--ppo-model", default=None,
                        help="for line and robustness; default: the shipped policies")
    return parser.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    for name in args.only:
        print(f"wrote {produce(name, args.out, args.ppo_model)}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
