"""Train PPO (stable-baselines3) on a diffdrive-gym env through the batched SB3 adapter.

The program is :mod:`diffdrive_zoo.train_ppo`; installed, run it as
``diffdrive-zoo train-ppo`` or ``python -m diffdrive_zoo.train_ppo``. This file is its
entry point in the repository.
"""

import sys

from diffdrive_zoo.train_ppo import main

if __name__ == "__main__":
    sys.exit(main())
