"""Train RLlib PPO (new API stack) on a diffdrive-gym id, the native vector env per runner.

The program is :mod:`diffdrive_zoo.train_rllib`; installed, run it as
``diffdrive-zoo train-rllib`` or ``python -m diffdrive_zoo.train_rllib``. This file is its
entry point in the repository.
"""

import sys

from diffdrive_zoo.train_rllib import main

if __name__ == "__main__":
    sys.exit(main())
