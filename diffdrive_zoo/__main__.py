"""``diffdrive-zoo <program> [args]`` (or ``python -m diffdrive_zoo``): run one program."""

from __future__ import annotations

import importlib
import sys

from agents import MissingExtraError, extra_needed_by
from diffdrive_zoo import PROGRAMS


def main(argv: list[str] | None = None) -> int:
    """Dispatch ``argv[0]`` to its program's ``main`` with the remaining arguments."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] in ("-h", "--help"):
        print("usage: diffdrive-zoo <program> [arguments]   (<program> --help for its own)\n"
              "programs: " + ", ".join(PROGRAMS))
        return 0 if argv else 2
    name, rest = argv[0], argv[1:]
    if name not in PROGRAMS:
        print(f"diffdrive-zoo: unknown program {name!r}; programs: {', '.join(PROGRAMS)}",
              file=sys.stderr)
        return 2
    program, sys.argv[0] = sys.argv[0], f"diffdrive-zoo {name}"  # argparse's usage line
    try:
        with extra_needed_by(f"diffdrive-zoo {name}"):
            return int(importlib.import_module(PROGRAMS[name]).main(rest) or 0)
    except MissingExtraError as error:
        print(f"diffdrive-zoo: {error}", file=sys.stderr)
        return 1
    finally:
        sys.argv[0] = program


if __name__ == "__main__":
    sys.exit(main())
