"""Reproduce the post's three open-loop experiments under both hub-force laws.

The program is :mod:`diffdrive_zoo.reproduce_post`; installed, run it as
``diffdrive-zoo reproduce-post`` or ``python -m diffdrive_zoo.reproduce_post``. This file is its
entry point in the repository.
"""

import sys

from diffdrive_zoo.reproduce_post import main

if __name__ == "__main__":
    sys.exit(main())
