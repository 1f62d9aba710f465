"""Derive the model afresh and write the derived kernel source shipped with the package
(``diffdrive_gym/simulation/derived/``, :func:`diffdrive_gym.simulation.model_source.ship`):
run it after changing ``model.py``, ``layout.py`` or ``model_source.py``.

    python scripts/derive_model.py
"""

import sys

from diffdrive_gym.simulation.model_source import ship


def main() -> int:
    for path in ship():
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
