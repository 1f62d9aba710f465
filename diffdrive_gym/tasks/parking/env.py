"""``DiffDriveParking-v0``: drive the post's robot to a goal pose and stop, with
mismatched motors; a goal env (Gymnasium-Robotics' conventions, SB3's HER)."""

from __future__ import annotations

from typing import Any

import numpy as np

from diffdrive_gym.engine.docs import fill
from diffdrive_gym.envs.env import DiffDriveEnv
from diffdrive_gym.envs.vector_env import DiffDriveVectorEnv
from diffdrive_gym.tasks.parking.ids import ENV_IDS
from diffdrive_gym.tasks.parking.quantities import ACHIEVED, DESIRED, GOAL_SIZE
from diffdrive_gym.tasks.parking.task import FlatParkingTask, ParkingTask


def _goals(name: str, value: Any) -> np.ndarray:
    try:
        goals = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        goals = np.full(GOAL_SIZE + 1, np.nan)
    if goals.ndim == 0 or goals.shape[-1] != GOAL_SIZE or not np.all(np.isfinite(goals)):
        raise ValueError(f"{name} must be finite goal vectors of shape (..., {GOAL_SIZE}), "
                         f"got {value!r}")
    return goals


class GoalMethods:
    """Gymnasium-Robotics' goal-env methods, vectorised over leading axes and computed by
    the task's compiled terms (so ``compute_reward(obs["achieved_goal"],
    obs["desired_goal"], info)`` equals the reward ``step`` returned, bit for bit). ``info``
    is not read (SB3's HER passes empty dicts); the env's own task (env 0's) weighs."""

    def _score(self, achieved_goal: Any, desired_goal: Any) -> tuple[np.ndarray, np.ndarray]:
        achieved = _goals("achieved_goal", achieved_goal)
        desired = _goals("desired_goal", desired_goal)
        try:
            achieved, desired = np.broadcast_arrays(achieved, desired)
        except ValueError:
            raise ValueError(f"achieved_goal {achieved.shape} and desired_goal "
                             f"{desired.shape} must broadcast") from None
        shape = achieved.shape[:-1]
        rows = np.zeros((int(np.prod(shape)), self.batch.quantities.shape[1]))
        rows[:, ACHIEVED] = achieved.reshape(-1, GOAL_SIZE)
        rows[:, DESIRED] = desired.reshape(-1, GOAL_SIZE)
        reward, status, _ = self.batch.score(rows)
        return reward.reshape(shape), status.reshape(shape)

    def compute_reward(self, achieved_goal: Any, desired_goal: Any, info: Any) -> Any:
        """The reward of reaching ``achieved_goal`` when ``desired_goal`` was asked, (..., 6)
        each: a float for one pair, an array of the leading shape for batches."""
        reward, _ = self._score(achieved_goal, desired_goal)
        return reward[()] if reward.ndim == 0 else reward

    def compute_terminated(self, achieved_goal: Any, desired_goal: Any, info: Any) -> Any:
        """Whether the pair is a success (the episode's only termination but a non-finite
        state): bool, or a bool array for batches."""
        _, status = self._score(achieved_goal, desired_goal)
        success = np.isin(status, self.batch.kernels.success_codes)
        return bool(success) if success.ndim == 0 else success

    def compute_truncated(self, achieved_goal: Any, desired_goal: Any, info: Any) -> Any:
        """False: the goal never truncates an episode (the time limit does)."""
        shape = np.broadcast_shapes(_goals("achieved_goal", achieved_goal).shape,
                                    _goals("desired_goal", desired_goal).shape)[:-1]
        return False if shape == () else np.zeros(shape, dtype=bool)


class DiffDriveParkingEnv(GoalMethods, DiffDriveEnv):
    DOC_TEMPLATE = """\
    The post's differential-drive robot, asked to drive to a goal pose and stop there.

    The motors' constants K1, K2 differ per episode, hidden from the policy, as in every
    task. A goal env in Gymnasium-Robotics' conventions (as highway-env's ``parking-v0``):
    the observation is a Dict of ``observation`` (what the robot senses of itself),
    ``achieved_goal`` (its pose and motion) and ``desired_goal`` (the goal pose, stopped),
    and ``env.unwrapped.compute_reward(achieved_goal, desired_goal, info)`` (vectorised)
    equals the reward ``step`` returns, so SB3's ``HerReplayBuffer`` works unmodified.

    {ids_table}

    ## Action space
    ``Box(-1, 1, (2,), float32)``: motor voltages V_i = a_i * ``v_max`` (24 V), clipped.

    ## Observation space
    ``Dict(achieved_goal: Box(-10, 10, (6,)), desired_goal: Box(-10, 10, (6,)),
    observation: Box(-10, 10, (8,)))``, float32. A goal vector is (x / 5 m, y / 5 m,
    cos theta, sin theta, v / 2 m/s, theta' / 2 rad/s): the achieved one the robot's true
    pose and motion (an exact localisation, as in Gymnasium-Robotics), the desired one the
    goal's pose with motion 0 (stopped; goals relabelled by HER may ask for the motion the
    robot had). The motion is in the goal, not only in the observation, so that every
    relabelled goal is one the robot achieved and ``compute_reward`` needs no ``info``
    (see ``diffdrive_gym.tasks.parking.quantities``). ``observation`` holds no goal, so
    relabelling leaves it valid. ``DiffDriveParkingFlat-v0`` (``DiffDriveParkingFlatEnv``)
    is the same task with one flat ``Box(-10, 10, (12,))``: the robot's terms then the
    goal in its frame, for PPO and agents without HER.

    {observation_table}

    ## Reward
    Costs (negative) and a bonus, computed from the goal vectors alone; the reward is
    {reward_range}:

    {reward_table}

    ## Starting state
    At rest at the origin, heading uniform in +-``start_heading`` (pi), K1 and K2 uniform
    in ``motor_constant_range``; the goal ``goal_distance_range`` (1 to 4 m) away in a
    uniform direction with a uniform heading. ``reset(options=...)`` takes ``"goal": (x,
    y, theta)``, ``"initial_pose": (x, y, theta)`` and ``"motor_constants": (K1, K2)``.

    ## Episode end
    Terminated on success (``info["is_success"]`` True in that step) or a non-finite
    state. Truncated after 400 steps (20 s).

    {termination_table}

    ## Info
    {info_table}

    ``info["distance_to_goal"]`` and ``info["heading_error"]`` at the end of an episode
    are its final errors; the step at which ``is_success`` turns True its time to park.

    ## Arguments
    ``params``, ``hub_force``, ``render_mode``, ``task`` (a ``ParkingTask``) and any
    setting of the task:

    {settings_table}

    Realism (``DiffDriveParkingRandomized-v0``): noise on the robot's own sensors (wheel
    rates, currents: the ``observation``), delay, randomised parameters; the goal vectors
    stay exact (the localisation), so ``compute_reward`` reproduces the reward there too.

    ## Version history
    - v0: the first parking task.
    """

    task_class = ParkingTask


DiffDriveParkingEnv.__doc__ = fill(DiffDriveParkingEnv.DOC_TEMPLATE,
                                   [e for e in ENV_IDS if "Flat" not in e.id], ParkingTask)


class DiffDriveParkingVectorEnv(GoalMethods, DiffDriveVectorEnv):
    """``num_envs`` copies of :class:`DiffDriveParkingEnv` stepped in one compiled call
    (Dict observations batched as Gymnasium's ``batch_space`` of the Dict: a dict of
    (num_envs, k) arrays), with the same vectorised ``compute_reward``."""

    task_class = ParkingTask


class DiffDriveParkingFlatEnv(DiffDriveEnv):
    DOC_TEMPLATE = """\
    The parking task (``DiffDriveParkingEnv``: drive to a goal pose and stop) with one
    flat Box observation, for PPO and agents that do not use HER.

    {ids_table}

    ## Action space
    ``Box(-1, 1, (2,), float32)``: motor voltages V_i = a_i * ``v_max`` (24 V), clipped.

    ## Observation space
    ``Box(-10, 10, (12,), float32)``: what the robot senses of itself, then the goal in
    its frame (its position ahead and to the left, and its heading relative to the
    robot's). No goal vectors, so no ``compute_reward`` (SB3 and Gymnasium-Robotics would
    take the env for a goal env).

    {observation_table}

    ## Reward
    As ``DiffDriveParking-v0``'s, {reward_range}:

    {reward_table}

    ## Starting state
    As ``DiffDriveParking-v0``'s: at rest at the origin, the goal 1 to 4 m away.

    ## Episode end
    Terminated on success or a non-finite state. Truncated after 400 steps (20 s).

    {termination_table}

    ## Info
    {info_table}

    ## Arguments
    {settings_table}

    ## Version history
    - v0: the first flat parking task.
    """

    task_class = FlatParkingTask


DiffDriveParkingFlatEnv.__doc__ = fill(DiffDriveParkingFlatEnv.DOC_TEMPLATE,
                                       [e for e in ENV_IDS if "Flat" in e.id],
                                       FlatParkingTask)


class DiffDriveParkingFlatVectorEnv(DiffDriveVectorEnv):
    """``num_envs`` copies of :class:`DiffDriveParkingFlatEnv` in one compiled call."""

    task_class = FlatParkingTask
