"""Write the live browser page of the robot (offline, self-contained: DIR/index.html).

The program is :mod:`diffdrive_zoo.web`; installed, run it as ``diffdrive-zoo web`` or
``python -m diffdrive_zoo.web``. This file is its entry point in the repository.
"""

import sys

from diffdrive_zoo.web import main

if __name__ == "__main__":
    sys.exit(main())
