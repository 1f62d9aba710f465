"""The line task: follow a straight line (``DiffDriveLine-v0``, ``-v1``, ``Randomized``)."""
