"""The parking task: drive to a goal pose and stop (``DiffDriveParking-v0``, a goal env).

- :mod:`~diffdrive_gym.tasks.parking.quantities`: the goal row, what the task measures
  (the achieved and desired goal vectors, the goal in the robot's frame, distance,
  heading error, speed, yaw rate) and the kernels that measure it;
- :mod:`~diffdrive_gym.tasks.parking.terms`: its observation, reward and termination
  terms;
- :mod:`~diffdrive_gym.tasks.parking.task`: :class:`ParkingTask` (settings, start
  distribution, reset option ``goal``, drawing, decoding);
- :mod:`~diffdrive_gym.tasks.parking.env`: the env classes (``compute_reward`` for HER);
- :mod:`~diffdrive_gym.tasks.parking.ids`: its registered ids.
"""
