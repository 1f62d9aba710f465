"""The benchmark's harness: sections, the report (printed and kept for JSON), timing helpers
and the command line. Sections live in the other modules of :mod:`benchmarks`, each
registered with :func:`section`::

    @section("env", "Gymnasium env steps per second")
    def bench_env(ctx: Context) -> None:
        ctx.report.value("steps_per_s", ..., "1/s")
        ctx.report.ratio("speedup", ..., ..., baseline="...")

Every figure is a median over repeats, and every speed claim a ratio against a baseline
measured in the same run (timings on a shared machine vary; same-run ratios much less).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import platform
import shutil
import statistics
import subprocess
import sys
import tarfile
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

import diffdrive_gym

REPO = Path(__file__).resolve().parent.parent
"""The repository the benchmark runs from (its ``scripts/`` and package sources)."""
CONTROL_DT = 0.05
"""s, one control step (the env's), the unit of a robot-step."""
V_MAX = 24.0
"""V, the largest voltage (the env's V_max): sets the probe speeds of stable_substeps."""
BASELINE_REVISION = "2df034a"
"""The revision issue 22 measured (before batched agents, the threaded step and the cold
start work): the baseline of the ``training`` and ``startup`` sections (``--baseline-rev``)."""


# --------------------------------------------------------------------------- reporting


class Report:
    """Prints results as they come and keeps them for the JSON file."""

    def __init__(self) -> None:
        self.sections: dict[str, dict[str, Any]] = {}
        self._current: dict[str, Any] = {}

    def begin(self, name: str, title: str) -> None:
        """Start a section: later values and ratios belong to it."""
        self._current = self.sections.setdefault(name, {"title": title})
        print(f"\n== {name}: {title}")

    def value(self, key: str, value: float, unit: str, note: str = "") -> None:
        """A measured figure (a median unless the note says otherwise)."""
        self._current[key] = {"value": value, "unit": unit, **({"note": note} if note else {})}
        print(f"  {key:<44} {_format(value, unit):>14}" + (f"   {note}" if note else ""))

    def ratio(self, key: str, numerator: float, denominator: float, *, baseline: str,
              target: float | None = None) -> float:
        """numerator / denominator, printed as "123x", with what it compares and the target."""
        ratio = numerator / denominator
        entry: dict[str, Any] = {"ratio": ratio, "baseline": baseline}
        line = f"  {key:<44} {ratio:>13.1f}x   ({baseline})"
        if target is not None:
            entry["target"] = target
            entry["target_met"] = bool(ratio >= target)
            line += f"   target >= {target:g}x: {'met' if ratio >= target else 'NOT MET'}"
        self._current[key] = entry
        print(line)
        return ratio

    def note(self, text: str) -> None:
        """A line of context (printed, not stored)."""
        print(f"  {text}")


def _format(value: float, unit: str) -> str:
    if unit == "s":
        if value < 1e-3:
            return f"{value * 1e6:.1f} us"
        if value < 1.0:
            return f"{value * 1e3:.2f} ms"
        return f"{value:.2f} s"
    if unit == "m":
        return f"{value:.6g} {unit}"
    if abs(value) >= 1e4:
        return f"{value:,.0f} {unit}"
    return f"{value:.4g} {unit}"


# --------------------------------------------------------------------------- harness


@dataclasses.dataclass
class Context:
    """What a section needs: the report, the repeat policy, and baselines shared by sections.

    Attributes:
        report: where results go.
        quick: fewer repeats and shorter runs (a smoke run, noisier numbers).
        options: command-line settings of particular sections (``baseline_rev``).
    """

    report: Report
    quick: bool = False
    options: dict[str, Any] = dataclasses.field(default_factory=dict)
    _shared: dict[str, Any] = dataclasses.field(default_factory=dict)

    def repeats(self, full: int, quick: int) -> int:
        """How many timed repeats a measurement gets."""
        return quick if self.quick else full

    def shared(self, key: str, compute: Callable[[], Any]) -> Any:
        """A baseline computed once per run and reused by every section that needs it."""
        if key not in self._shared:
            self._shared[key] = compute()
        return self._shared[key]

    def store(self, key: str, value: Any) -> None:
        """Set a shared baseline (e.g. one a section has just measured)."""
        self._shared[key] = value


@dataclasses.dataclass(frozen=True)
class Section:
    """A named benchmark: ``function(ctx)`` reports through ``ctx.report``."""

    name: str
    title: str
    function: Callable[[Context], None]


SECTIONS: dict[str, Section] = {}


def section(name: str, title: str) -> Callable[[Callable[[Context], None]], Callable]:
    """Register a benchmark section under ``name`` (run in registration order)."""

    def register(function: Callable[[Context], None]) -> Callable[[Context], None]:
        if name in SECTIONS:
            raise ValueError(f"benchmark section {name!r} is already registered")
        SECTIONS[name] = Section(name, title, function)
        return function

    return register


def order_sections(names: tuple[str, ...]) -> None:
    """Put the registered sections in the order of ``names`` (each registered one, once)."""
    if sorted(names) != sorted(SECTIONS):
        raise ValueError(f"the order {names} must name each section of {sorted(SECTIONS)} once")
    ordered = {name: SECTIONS[name] for name in names}
    SECTIONS.clear()
    SECTIONS.update(ordered)


def median_seconds(function: Callable[[], object], repeats: int, warmup: bool = False) -> float:
    """Median wall time of ``repeats`` calls of ``function`` (s), after an untimed call if asked."""
    if warmup:
        function()
    samples = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        samples.append(time.perf_counter() - start)
    return statistics.median(samples)


def rate_per_second(step: Callable[[], object], work_per_step: float, budget: float) -> float:
    """work_per_step * calls / elapsed, calling ``step`` until ``budget`` s have passed."""
    calls = 0
    start = time.perf_counter()
    while True:
        step()
        calls += 1
        elapsed = time.perf_counter() - start
        if elapsed >= budget and calls >= 2:
            return work_per_step * calls / elapsed



def child_environment(cache: Path, package_root: Path | None = None) -> dict[str, str]:
    """The benchmark's environment with the kernel cache at ``cache`` and this package (or
    the tree at ``package_root``) first on the path; numba's own cache goes beside the
    kernels (NUMBA_CACHE_DIR removed)."""
    env = dict(os.environ)
    env["DIFFDRIVE_GYM_CACHE_DIR"] = str(cache)
    env.pop("NUMBA_CACHE_DIR", None)
    root = str(package_root or Path(diffdrive_gym.__file__).resolve().parent.parent)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (root, env.get("PYTHONPATH")) if p)
    return env


def time_process(code: str, env: dict[str, str]) -> tuple[float, dict]:
    """Wall time (s) of ``python -c code`` in a fresh process, and its JSON output (if any).

    The child runs in the first directory of ``env``'s PYTHONPATH (``python -c`` puts its
    working directory first on the path: the package there is the one imported)."""
    cwd = env.get("PYTHONPATH", "").split(os.pathsep)[0] or None
    start = time.perf_counter()
    done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                          timeout=300, cwd=cwd)
    elapsed = time.perf_counter() - start
    if done.returncode != 0:
        raise RuntimeError(f"child process failed:\n{done.stderr}")
    lines = done.stdout.strip().splitlines()
    return elapsed, (json.loads(lines[-1]) if lines else {})


def baseline_tree(revision: str, directory: Path) -> Path:
    """The files of ``revision`` of this repository, extracted into ``directory``."""
    archive = subprocess.run(["git", "-C", str(REPO), "archive", "--format=tar", revision],
                             capture_output=True, check=True).stdout
    with tempfile.TemporaryFile() as handle:
        handle.write(archive)
        handle.seek(0)
        with tarfile.open(fileobj=handle) as tar:
            tar.extractall(directory, filter="data")
    return directory


def empty_directory(path: Path) -> None:
    """Remove everything in ``path`` (kept itself)."""
    for child in path.iterdir():
        if child.is_dir():
            shutil.rmtree(child)
        else:
            child.unlink()


# --------------------------------------------------------------------------- main


def machine_info() -> dict[str, Any]:
    """Where the numbers were measured."""
    import numba
    import scipy
    import sympy

    return {
        "python": platform.python_version(),
        "platform": platform.platform(),
        "cpu_count": os.cpu_count(),
        "load_average_1min_at_start": os.getloadavg()[0],  # other jobs share the machine
        "numpy": np.__version__,
        "numba": numba.__version__,
        "scipy": scipy.__version__,
        "sympy": sympy.__version__,
        "diffdrive_gym": diffdrive_gym.__version__,
    }


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description="diffdrive-gym benchmarks, each figure "
                                     "beside a baseline measured in the same run")
    parser.add_argument("--only", action="append", metavar="NAME",
                        help="run only this section (repeatable, or comma-separated)")
    parser.add_argument("--quick", action="store_true", help="fewer repeats (a smoke run)")
    parser.add_argument("--json", type=Path, metavar="PATH", help="also write results as JSON")
    parser.add_argument("--list", action="store_true", help="list the sections and exit")
    parser.add_argument("--baseline-rev", default=None, metavar="REV",
                        help="training, startup: the git revision to compare with (default: "
                             f"{BASELINE_REVISION})")
    return parser.parse_args(argv)


def selected_sections(only: list[str] | None) -> list[Section]:
    """The sections to run, in registration order; ValueError for unknown names."""
    if not only:
        return list(SECTIONS.values())
    names = [name.strip() for entry in only for name in entry.split(",") if name.strip()]
    unknown = [name for name in names if name not in SECTIONS]
    if unknown:
        raise ValueError(f"--only: unknown section(s) {unknown}; allowed: {list(SECTIONS)}")
    return [SECTIONS[name] for name in SECTIONS if name in names]


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    if args.list:
        for entry in SECTIONS.values():
            print(f"{entry.name:<12} {entry.title}")
        return 0
    try:
        sections = selected_sections(args.only)
    except ValueError as error:
        print(error, file=sys.stderr)
        return 2
    info = machine_info()
    print("diffdrive-gym benchmark ({}); ".format("quick" if args.quick else "full")
          + ", ".join(f"{k} {v}" for k, v in info.items()))
    ctx = Context(report=Report(), quick=args.quick,
                  options={"baseline_rev": args.baseline_rev})
    start = time.perf_counter()
    for entry in sections:
        ctx.report.begin(entry.name, entry.title)
        section_start = time.perf_counter()
        entry.function(ctx)
        elapsed = time.perf_counter() - section_start
        load = os.getloadavg()[0]
        ctx.report.sections[entry.name].update(section_seconds=elapsed, load_average_1min=load)
        print(f"  ({entry.name}: {elapsed:.1f} s; 1-min load average {load:.2f} on "
              f"{os.cpu_count()} cores: other jobs inflate the timings)")
    total = time.perf_counter() - start
    print(f"\ntotal benchmark time {total:.1f} s")
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(
            {"machine": info, "quick": args.quick, "total_seconds": total,
             "sections": ctx.report.sections}, indent=2))
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
