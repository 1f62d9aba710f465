"""Named slots of the per-robot arrays that the env's compiled step reads and writes.

Every task shares this layout, so a term written for one task works in another:

- ``settings`` (N_SETTINGS,) float64, one row for the whole env: ``SET_*``.
- ``errors`` (n, N_ERRORS) float64, what the reference geometry says about each robot
  after each step: ``ERR_*`` (cross-track error m, left of the reference > 0; heading
  error rad in [-pi, pi); progress m along the reference; forward speed m/s; the
  reference's curvature 1/m at the robot and at ``N_PREVIEW`` distances ahead).
- ``memory`` (n, N_MEMORY) float64, what the env keeps between steps: ``MEM_*`` (the
  cross-track integral m s (of the *measured* error), the previous commanded actions,
  the reference's search index, whether the reference has matched the robot since the
  reset and the progress there, the action delay, the last encoder counts), followed by
  the action-delay queue.
- ``noise`` (n,) uint64, each robot's sensor-noise generator state (splitmix64), seeded
  from the env's RNG at reset when the task has observation noise.

:mod:`diffdrive_gym.simulation.codegen` emits these names into the generated module
(``SLOT_CONSTANTS``); kernels import them from here.
"""

SETTING_NAMES = ("control_dt", "v_max", "v_ref", "observation_bound", "integral_limit",
                 "noise_on", "noise_cross_track_error", "noise_heading_error",
                 "noise_wheel_rates", "noise_currents", "encoder_ticks")
(SET_CONTROL_DT, SET_V_MAX, SET_V_REF, SET_OBSERVATION_BOUND, SET_INTEGRAL_LIMIT,
 SET_NOISE_ON, SET_NOISE_CROSS_TRACK, SET_NOISE_HEADING, SET_NOISE_WHEEL_RATE,
 SET_NOISE_CURRENT, SET_ENCODER_TICKS) = range(len(SETTING_NAMES))
N_SETTINGS = len(SETTING_NAMES)

N_PREVIEW = 3
(ERR_CROSS_TRACK, ERR_HEADING, ERR_PROGRESS, ERR_SPEED, ERR_CURVATURE,
 ERR_PREVIEW_0, ERR_PREVIEW_1, ERR_PREVIEW_2) = range(5 + N_PREVIEW)
N_ERRORS = 5 + N_PREVIEW

(MEM_INTEGRAL, MEM_PREVIOUS_ACTION_1, MEM_PREVIOUS_ACTION_2, MEM_REFERENCE_INDEX,
 MEM_REFERENCE_STARTED, MEM_PROGRESS_ORIGIN, MEM_DELAY, MEM_ENCODER_1,
 MEM_ENCODER_2) = range(9)
N_MEMORY = 9
"""Fixed memory slots; the action-delay queue follows them: ``MEM_DELAY`` (this
episode's delay k, control steps) pairs of commanded actions, oldest first, from column
``N_MEMORY``."""

ACT_1, ACT_2 = range(2)
"""The two components of an action row (motor 1, motor 2)."""

STATUS_RUNNING = 0
"""Status 0: the episode goes on; k >= 1: the task's k-th termination term fired."""

SLOT_CONSTANTS: dict[str, int] = {
    name: value for name, value in globals().items()
    if name.isupper() and isinstance(value, int) and name.split("_")[0] in
    ("SET", "ERR", "MEM", "N", "STATUS", "ACT")
}
