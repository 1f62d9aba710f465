"""The engine: runs any task on a batch of robots, and knows no task's words.

A task (:class:`~diffdrive_gym.engine.task.Task`, one folder of
:mod:`diffdrive_gym.tasks` each) declares its settings
(:mod:`~diffdrive_gym.engine.settings`), geometry (:mod:`~diffdrive_gym.engine.geometry`),
quantities, memory, terms (:mod:`~diffdrive_gym.engine.terms`; the robot's own in
:mod:`~diffdrive_gym.engine.robot_terms`), start distribution, shapes to draw
(:mod:`~diffdrive_gym.engine.shapes`) and decoding; :mod:`~diffdrive_gym.engine.assemble`
compiles them with the shared step (:mod:`~diffdrive_gym.engine.step`, slots in
:mod:`~diffdrive_gym.engine.slots`) into one numba module, and
:class:`~diffdrive_gym.engine.batch.RobotBatch` keeps the per-robot arrays and steps
them; a task's start draws go through :mod:`~diffdrive_gym.engine.draws`.
:mod:`~diffdrive_gym.engine.docs` writes the MDP tables from the same definitions, per
registered id.
"""
