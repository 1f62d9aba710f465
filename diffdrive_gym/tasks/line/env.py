"""``DiffDriveLine-v0`` / ``-v1``: drive the post's robot along a straight line with
mismatched motors."""

from __future__ import annotations

from diffdrive_gym.engine.docs import fill
from diffdrive_gym.envs.env import DiffDriveEnv
from diffdrive_gym.envs.vector_env import DiffDriveVectorEnv
from diffdrive_gym.tasks.line.ids import ENV_IDS
from diffdrive_gym.tasks.line.task import LineTask


class DiffDriveLineEnv(DiffDriveEnv):
    DOC_TEMPLATE = """\
    The post's differential-drive robot, asked to follow a straight line at a set speed.

    The two motors' constants K1, K2 differ per episode (the post's point: a 1 % weaker
    motor drifts about 2.5 m in 10 s open loop), and they are hidden from the policy.

    {ids_table}

    ## Action space
    ``Box(-1, 1, (2,), float32)``: motor voltages V_i = a_i * ``v_max`` (24 V). Actions
    outside [-1, 1] are clipped; a non-finite action or a wrong shape raises ValueError
    (the env is unchanged and keeps working).

    ## Observation space
    ``Box(-10, 10, (12,), float32)`` (more with ``extra_observations``), each component
    clipped to +-10 (normal driving stays within about +-2); only what a real robot
    senses or computes. ``env.observation_names`` names them:

    {observation_table}

    ## Reward
    reward = prod(gates) * sum(weight * summand) * prod(1 - weight * penalty),
    {reward_range}:

    {reward_table}

    With the v0 defaults: ``r_speed * (0.7 r_track + 0.3 r_heading) * (1 - 0.1 effort)``.
    The speed gate multiplies everything, so parking on the line (v = 0: exp(-16)) or
    backing up scores about 0 while tracking at v_ref scores about 1; rewards are never
    negative, so ending an episode early never pays. ``info["reward_<term>"]`` holds
    each term's value. The optional terms (``approach``, ``action_rate``) exist when
    their weight is > 0 when the env is made; their weight may then change between
    episodes (also to 0), but a term that was not made cannot be switched on later
    (ValueError: make a new env).

    ## Starting state
    At rest, K1 and K2 independently uniform in ``motor_constant_range`` (0.95, 1.05),
    offset across the line uniform in +-``start_offset`` (0.5 m), heading error uniform in
    +-``start_heading`` (0.3 rad). ``reset(options=...)`` overrides with
    ``"motor_constants": (K1, K2)`` (within ``motor_constant_bounds``, default
    (0.9, 1.1)) and ``"initial_pose": (x, y, theta)``; unknown keys or invalid values
    raise ValueError.

    ## Episode end
    Terminated by the termination terms (or a non-finite state, which is then held at
    its last finite value, so observations stay finite); ``info["termination_reason"]``
    is the code, ``env.termination_reasons`` names the codes:

    {termination_table}

    Truncated after 400 steps (20 s) by the registration's ``max_episode_steps``.

    ## Info
    On reset and every step, numpy scalars and arrays:

    {info_table}

    ## Arguments
    ``params`` (RobotParams or dict of its fields; K1, K2 are drawn per episode),
    ``hub_force`` ("wheel" or "post"), ``render_mode`` (None, "rgb_array" or "human"),
    ``task`` (a ``LineTask``) and any setting of the task (the values of each id):

    {settings_table}

    Settings that may change between episodes are attributes, settable between episodes
    (``set_attr`` in every vectorisation mode). The RK4 substeps per control step are
    fixed when the env is made from the model's fastest pole over
    ``motor_constant_bounds`` (margin 2; ``core.stable_substeps``), so the same seed and
    options give the same episode bit for bit whatever came before.

    ## Version history
    - v1: the reward gains the action-rate penalty (``action_rate_weight``), so a policy
      is paid for smooth motor commands.
    - v0: the original line task.
    """

    task_class = LineTask


DiffDriveLineEnv.__doc__ = fill(DiffDriveLineEnv.DOC_TEMPLATE, ENV_IDS, LineTask)


class DiffDriveLineVectorEnv(DiffDriveVectorEnv):
    """``num_envs`` copies of :class:`DiffDriveLineEnv` stepped in one compiled call; see
    :class:`~diffdrive_gym.envs.vector_env.DiffDriveVectorEnv` for the vector contract."""

    task_class = LineTask
