"""Evaluate every agent on one fixed, seeded set of episodes of the line or the path task.

The program is :mod:`diffdrive_zoo.evaluate`; installed, run it as
``diffdrive-zoo evaluate`` or ``python -m diffdrive_zoo.evaluate``. This file is its
entry point in the repository.
"""

import sys

from diffdrive_zoo.evaluate import main

if __name__ == "__main__":
    sys.exit(main())
