"""``DiffDrivePath-v0`` / ``-v1``: follow a smooth curved path with mismatched motors."""

from __future__ import annotations

from diffdrive_gym.engine.docs import fill
from diffdrive_gym.envs.env import DiffDriveEnv
from diffdrive_gym.envs.vector_env import DiffDriveVectorEnv
from diffdrive_gym.tasks.path.ids import ENV_IDS
from diffdrive_gym.tasks.path.task import PathTask


class DiffDrivePathEnv(DiffDriveEnv):
    DOC_TEMPLATE = """The post's robot, asked to follow a smooth curved path at a set speed.

    The line task (``DiffDriveLineEnv``) with a path for the line: the same actions,
    motor mismatch, reward, terminations and arguments, with every error measured against
    the path and four more observations, its curvature at the robot and ahead.

    {ids_table}

    ## Path
    Per episode a random curve from the env's RNG
    (``diffdrive_gym.tasks.path.geometry.random_path``): straights and arcs joined by
    clothoid ramps, so the curvature is continuous and within
    +-``max_curvature`` (0.3 1/m), ``path_length`` (80 m) long, starting at the origin
    along +x. Or the reset option ``"path"``: (n, 2) waypoints, followed along the C2
    cubic spline through them (see ``PathTask``); ``diffdrive_gym.tasks.path.geometry`` has
    ``circle_waypoints``, ``figure_eight_waypoints`` and ``sine_lane_waypoints``.

    ## Action space
    ``Box(-1, 1, (2,), float32)``: motor voltages V_i = a_i * ``v_max`` (24 V), clipped to
    [-1, 1], as on the line.

    ## Errors
    Against the nearest point of the path, searched near the last match (O(1) per step;
    the whole path once after a reset): signed cross-track error (left > 0), heading error
    against the tangent, progress (m of arc length from the start's projection,
    ``info["progress"]``).

    ## Observation space
    ``Box(-10, 10, (16,), float32)``, ``env.observation_names``:

    {observation_table}

    ## Reward
    The line's reward, {reward_range}:

    {reward_table}

    ## Starting state
    At rest at the path's first point, offset across it uniform in +-``start_offset``
    (0.5 m) and turned by a heading error uniform in +-``start_heading`` (0.3 rad), K1
    and K2 independently uniform in ``motor_constant_range``. ``reset(options=...)``
    takes ``"path"`` (waypoints), ``"motor_constants"`` and ``"initial_pose"`` as on the
    line.

    ## Episode end
    {termination_table}

    Truncated after 400 steps (20 s).

    ## Info
    {info_table}

    ## Arguments
    As the line env's, with the path's settings for the line's:

    {settings_table}

    ## Version history
    - v1: the reward gains the action-rate penalty (``action_rate_weight``).
    - v0: the first path task.
    """

    task_class = PathTask


DiffDrivePathEnv.__doc__ = fill(DiffDrivePathEnv.DOC_TEMPLATE, ENV_IDS, PathTask)


class DiffDrivePathVectorEnv(DiffDriveVectorEnv):
    """``num_envs`` copies of :class:`DiffDrivePathEnv` stepped in one compiled call."""

    task_class = PathTask
