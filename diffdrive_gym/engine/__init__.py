"""The engine: runs any task on a batch of robots.

A task (:mod:`diffdrive_gym.tasks`) names its terms (:mod:`~diffdrive_gym.engine.terms`);
:mod:`~diffdrive_gym.engine.assemble` compiles them with the shared step
(:mod:`~diffdrive_gym.engine.step`) into one numba module, and
:class:`~diffdrive_gym.engine.batch.RobotBatch` keeps the per-robot arrays and steps them.
:mod:`~diffdrive_gym.engine.docs` writes the MDP tables from the same terms.
"""
