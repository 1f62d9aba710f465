"""Export the robot model and its controllers for deployment (C99 headers, ONNX, example).

Usage::

    python scripts/export.py --out DIR [--hub-force wheel|seed] [--policy MODEL.zip]
                             [--stats VECNORMALIZE.pkl]

writes DIR/diffdrive_model.h, DIR/diffdrive_controllers.h, DIR/ppo_policy.onnx and
DIR/example.c (see ``agents/export.py``). Then::

    cd DIR && cc -std=c99 -O2 -Wall -Wextra -Werror example.c -lm -o example && ./example
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from diffdrive_gym.simulation.layout import HUB_FORCE_LAWS


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, required=True, metavar="DIR",
                        help="output directory (created if missing; must not be a file)")
    parser.add_argument("--hub-force", choices=HUB_FORCE_LAWS, default="wheel",
                        help="hub-force law of the model and the LQR design (default: wheel)")
    parser.add_argument("--policy", type=Path, metavar="MODEL.zip",
                        help="an SB3 PPO model file (default: the shipped policy)")
    parser.add_argument("--stats", type=Path, metavar="VECNORMALIZE.pkl",
                        help="its VecNormalize statistics (default: beside the model)")
    return parser.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    if args.out.exists() and not args.out.is_dir():
        print(f"export.py: error: --out {str(args.out)!r} exists and is not a directory",
              file=sys.stderr)
        return 2
    from agents.export import export

    try:
        paths = export(args.out, args.hub_force, args.policy, args.stats)
    except ValueError as error:
        print(f"export.py: error: {error}", file=sys.stderr)
        return 2
    for path in paths:
        print(f"wrote {path} ({path.stat().st_size:,} bytes)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
