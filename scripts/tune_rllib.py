"""A Ray Tune grid over PPO's learning rate and one env_config key (RLlib, native vector env).

The program is :mod:`diffdrive_zoo.tune_rllib`; installed, run it as
``diffdrive-zoo tune-rllib`` or ``python -m diffdrive_zoo.tune_rllib``. This file is its
entry point in the repository.
"""

import sys

from diffdrive_zoo.tune_rllib import main

if __name__ == "__main__":
    sys.exit(main())
