"""Named slots of the per-robot arrays that every task's compiled step shares.

The engine owns only what every task has (the robot, its actuation and sensors); a task
appends its own slots after these (its ``ROW_SETTINGS``, ``MEMORY`` and ``QUANTITIES``,
emitted into its compiled module as ``SET_*``, ``MEM_*`` and ``QTY_*``; see
:class:`diffdrive_gym.engine.task.Task`):

- ``settings`` (n, N_SETTINGS) float64, per robot: ``SET_*`` (control period, voltage
  scale, observation bound, whether sensor noise is on, encoder ticks per revolution and
  the robot's sensors' noise), then the task's row settings and its quantities' noise.
- ``memory`` (n, N_MEMORY + 2 d) float64, what is kept between steps: ``MEM_*`` (the
  previous commanded actions, this episode's action delay k, the last encoder counts),
  then the task's memory, then the action-delay queue (k pairs of commanded actions,
  oldest first, from column ``N_MEMORY``; d is the longest delay the task may draw).
- ``noise`` (n,) uint64, each robot's sensor-noise generator state (splitmix64), seeded
  from the env's RNG at reset when the task has observation noise.
- ``quantities`` (n, N_QUANTITIES) float64: only the task's (``QTY_*``).

:mod:`diffdrive_gym.simulation.codegen` emits these names into the generated module
(``SLOT_CONSTANTS`` and the task's own); kernels import them from here.
"""

from __future__ import annotations

from collections.abc import Sequence

ENGINE_SETTING_NAMES = ("control_dt", "v_max", "observation_bound", "noise_on",
                        "encoder_ticks", "noise_wheel_rates", "noise_currents")
(SET_CONTROL_DT, SET_V_MAX, SET_OBSERVATION_BOUND, SET_NOISE_ON, SET_ENCODER_TICKS,
 SET_NOISE_WHEEL_RATES, SET_NOISE_CURRENTS) = range(len(ENGINE_SETTING_NAMES))
N_ENGINE_SETTINGS = len(ENGINE_SETTING_NAMES)

ENGINE_MEMORY_NAMES = ("previous_action_1", "previous_action_2", "delay", "encoder_1",
                       "encoder_2")
(MEM_PREVIOUS_ACTION_1, MEM_PREVIOUS_ACTION_2, MEM_DELAY, MEM_ENCODER_1,
 MEM_ENCODER_2) = range(len(ENGINE_MEMORY_NAMES))
N_ENGINE_MEMORY = len(ENGINE_MEMORY_NAMES)

ROBOT_SENSORS = {"wheel_rates": "rad/s", "currents": "A"}
"""The robot's own sensors (encoders, current sensors) and the unit of their noise: every
task's ``observation_noise`` takes these beside its own measured quantities."""

ACT_1, ACT_2 = range(2)
"""The two components of an action row (motor 1, motor 2)."""

STATUS_RUNNING = 0
"""Status 0: the episode goes on; k >= 1: the task's k-th termination term fired."""

SLOT_CONSTANTS: dict[str, int] = {
    name: value for name, value in globals().items()
    if name.isupper() and isinstance(value, int) and name.split("_")[0] in
    ("SET", "MEM", "N", "STATUS", "ACT")
}
"""The engine's slots, emitted into every task's compiled module."""


def slot_constants(prefix: str, names: Sequence[str], start: int = 0) -> dict[str, int]:
    """``{PREFIX_NAME: start + k}`` for each name: how a task's slots are named."""
    return {f"{prefix}_{name.upper()}": start + k for k, name in enumerate(names)}
