"""The path task: follow a smooth curved path (``DiffDrivePath-v0``, ``-v1``, ``Randomized``)."""
