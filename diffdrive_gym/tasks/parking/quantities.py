"""What the parking task measures: the goal row, its quantities and their kernels.

The goal vectors are what Gymnasium-Robotics' goal envs call ``achieved_goal`` and
``desired_goal``, six numbers each: the pose (x / POSITION_SCALE, y / POSITION_SCALE,
cos theta, sin theta) and the motion (v / SPEED_SCALE, theta' / YAW_RATE_SCALE) of the
robot, or of the goal (whose motion is 0: stopped). They are rounded to float32 (what the
observation holds), so the reward and the success test computed from them in the step
equal what ``compute_reward`` computes from the observation, bit for bit.

Why the motion is in the goal: success needs the robot stopped at the pose. With the
speed only in the observation, a goal that HER relabels from a later achieved pose would
still demand a stop there, which the robot rarely made while passing through, so the
relabelled successes HER learns from would be rare; with the motion in the goal, every
relabelled goal is exactly what the robot achieved at that step (the pose at that speed),
as in highway-env's ``parking-v0`` (whose goal holds vx, vy too). And ``compute_reward``
needs no ``info`` (SB3's HER passes empty ones by default). The real goals always ask
for motion 0.
"""

from __future__ import annotations

import math

import numpy as np

from diffdrive_gym.engine.geometry import Geometry, wrap_angle
from diffdrive_gym.engine.slots import SET_OBSERVATION_BOUND
from diffdrive_gym.engine.step import clip
from diffdrive_gym.engine.task import Quantity
from diffdrive_gym.simulation.codegen import kernel
from diffdrive_gym.simulation.layout import P_R, P_W, S_PHI1_DOT, S_PHI2_DOT, S_THETA, S_X, S_Y

POSITION_SCALE = 5.0  # m: goal-vector positions are x / 5 m (clipped to +-10: +-50 m)
SPEED_SCALE = 2.0  # m/s
YAW_RATE_SCALE = 2.0  # rad/s
GOAL_NAMES = ("x", "y", "cos_heading", "sin_heading", "speed", "yaw_rate")
"""The components of a goal vector (``achieved_goal``, ``desired_goal``)."""
GOAL_UNITS = ("x / 5 m", "y / 5 m", "cos theta", "sin theta", "v / 2 m/s", "theta' / 2 rad/s")

GOAL_X, GOAL_Y, GOAL_HEADING = range(3)
GOAL_GEOMETRY_LENGTH = 3

QUANTITIES = (
    *(Quantity(f"achieved_{name}", unit, f"the achieved goal's {name} (float32)", info=False)
      for name, unit in zip(GOAL_NAMES, GOAL_UNITS, strict=True)),
    *(Quantity(f"desired_{name}", unit, f"the desired goal's {name} (float32)", info=False)
      for name, unit in zip(GOAL_NAMES, GOAL_UNITS, strict=True)),
    Quantity("distance_to_goal", "m", "distance of the wheel-base centre from the goal"),
    Quantity("heading_error", "rad", "heading - the goal's heading, in [-pi, pi)"),
    Quantity("goal_forward", "m", "the goal ahead of the robot (in its frame)", info=False),
    Quantity("goal_left", "m", "the goal to the robot's left (in its frame)", info=False),
    Quantity("speed", "m/s", "forward speed of the wheel-base centre, r (phi1' + phi2') / 2"),
    Quantity("yaw_rate", "rad/s", "theta' = r (phi1' - phi2') / 2w"),
)
(QTY_ACHIEVED_X, QTY_ACHIEVED_Y, QTY_ACHIEVED_COS_HEADING, QTY_ACHIEVED_SIN_HEADING,
 QTY_ACHIEVED_SPEED, QTY_ACHIEVED_YAW_RATE,
 QTY_DESIRED_X, QTY_DESIRED_Y, QTY_DESIRED_COS_HEADING, QTY_DESIRED_SIN_HEADING,
 QTY_DESIRED_SPEED, QTY_DESIRED_YAW_RATE,
 QTY_DISTANCE_TO_GOAL, QTY_HEADING_ERROR, QTY_GOAL_FORWARD, QTY_GOAL_LEFT, QTY_SPEED,
 QTY_YAW_RATE) = range(len(QUANTITIES))
ACHIEVED = slice(QTY_ACHIEVED_X, QTY_ACHIEVED_YAW_RATE + 1)
DESIRED = slice(QTY_DESIRED_X, QTY_DESIRED_YAW_RATE + 1)
GOAL_SIZE = len(GOAL_NAMES)



@kernel()
def goal_component(value, bound):
    """``value`` clipped to +-bound and rounded to float32, as the observation holds it."""
    return float(np.float32(clip(value, bound)))


@kernel()
def goal_errors(s, p, settings, geometry, memory, quantities):
    """The goal vectors (achieved: the robot's true pose and motion; desired: the goal,
    stopped), the distance and heading error to the goal, and the goal in the robot's
    frame."""
    bound = settings[SET_OBSERVATION_BOUND]
    theta = s[S_THETA]
    speed = 0.5 * p[P_R] * (s[S_PHI1_DOT] + s[S_PHI2_DOT])
    yaw_rate = p[P_R] / (2.0 * p[P_W]) * (s[S_PHI1_DOT] - s[S_PHI2_DOT])
    quantities[QTY_ACHIEVED_X] = goal_component(s[S_X] / POSITION_SCALE, bound)
    quantities[QTY_ACHIEVED_Y] = goal_component(s[S_Y] / POSITION_SCALE, bound)
    quantities[QTY_ACHIEVED_COS_HEADING] = goal_component(math.cos(theta), bound)
    quantities[QTY_ACHIEVED_SIN_HEADING] = goal_component(math.sin(theta), bound)
    quantities[QTY_ACHIEVED_SPEED] = goal_component(speed / SPEED_SCALE, bound)
    quantities[QTY_ACHIEVED_YAW_RATE] = goal_component(yaw_rate / YAW_RATE_SCALE, bound)
    goal_heading = geometry[GOAL_HEADING]
    quantities[QTY_DESIRED_X] = goal_component(geometry[GOAL_X] / POSITION_SCALE, bound)
    quantities[QTY_DESIRED_Y] = goal_component(geometry[GOAL_Y] / POSITION_SCALE, bound)
    quantities[QTY_DESIRED_COS_HEADING] = goal_component(math.cos(goal_heading), bound)
    quantities[QTY_DESIRED_SIN_HEADING] = goal_component(math.sin(goal_heading), bound)
    quantities[QTY_DESIRED_SPEED] = 0.0
    quantities[QTY_DESIRED_YAW_RATE] = 0.0
    dx = geometry[GOAL_X] - s[S_X]
    dy = geometry[GOAL_Y] - s[S_Y]
    quantities[QTY_DISTANCE_TO_GOAL] = math.sqrt(dx * dx + dy * dy)
    quantities[QTY_HEADING_ERROR] = wrap_angle(theta - goal_heading)
    quantities[QTY_GOAL_FORWARD] = math.cos(theta) * dx + math.sin(theta) * dy
    quantities[QTY_GOAL_LEFT] = -math.sin(theta) * dx + math.cos(theta) * dy


@kernel()
def robot_motion(s, p, quantities):
    """The forward speed r (phi1' + phi2') / 2 (m/s) and yaw rate r (phi1' - phi2') / 2w
    (rad/s) from the (true or measured) wheel rates."""
    quantities[QTY_SPEED] = 0.5 * p[P_R] * (s[S_PHI1_DOT] + s[S_PHI2_DOT])
    quantities[QTY_YAW_RATE] = p[P_R] / (2.0 * p[P_W]) * (s[S_PHI1_DOT] - s[S_PHI2_DOT])


GOAL = Geometry("goal", goal_errors, (wrap_angle, clip, goal_component),
                {"GOAL_X": GOAL_X, "GOAL_Y": GOAL_Y, "GOAL_HEADING": GOAL_HEADING,
                 "POSITION_SCALE": POSITION_SCALE, "SPEED_SCALE": SPEED_SCALE,
                 "YAW_RATE_SCALE": YAW_RATE_SCALE},
                GOAL_GEOMETRY_LENGTH)


def goal_row(goal: np.ndarray) -> np.ndarray:
    """The geometry row (3,) of the goal pose (x m, y m, theta rad)."""
    row = np.empty(GOAL_GEOMETRY_LENGTH)
    row[GOAL_X], row[GOAL_Y], row[GOAL_HEADING] = goal
    return row


def goal_vectors(pose: np.ndarray, motion: np.ndarray | None = None) -> np.ndarray:
    """Goal vectors (..., 6) of poses (..., 3) (x m, y m, theta rad) moving at
    ``motion`` (..., 2) (v m/s, theta' rad/s; default stopped), as the env writes them."""
    pose = np.asarray(pose, dtype=np.float64)
    motion = np.zeros((*pose.shape[:-1], 2)) if motion is None else np.asarray(motion)
    vector = np.stack([pose[..., 0] / POSITION_SCALE, pose[..., 1] / POSITION_SCALE,
                       np.cos(pose[..., 2]), np.sin(pose[..., 2]),
                       motion[..., 0] / SPEED_SCALE, motion[..., 1] / YAW_RATE_SCALE], -1)
    return np.clip(vector, -10.0, 10.0).astype(np.float32)
