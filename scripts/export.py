"""Export the robot model and its controllers for deployment (C99 headers, ONNX, example).

The program is :mod:`diffdrive_zoo.export`; installed, run it as
``diffdrive-zoo export`` or ``python -m diffdrive_zoo.export``. This file is its
entry point in the repository.
"""

import sys

from diffdrive_zoo.export import main

if __name__ == "__main__":
    sys.exit(main())
