"""Robustness table: every agent under the conditions a real robot meets.

The program is :mod:`diffdrive_zoo.robustness`; installed, run it as
``diffdrive-zoo robustness`` or ``python -m diffdrive_zoo.robustness``. This file is its
entry point in the repository.
"""

import sys

from diffdrive_zoo.robustness import main

if __name__ == "__main__":
    sys.exit(main())
