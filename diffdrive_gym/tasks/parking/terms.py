"""The parking task's terms: their kernels and declarations.

The reward and the success test read only the goal vectors (the ``achieved_*`` and
``desired_*`` quantities), so ``compute_reward`` can recompute them from any pair of
goal vectors with the same compiled kernels (``ParkingTask.REWARD_FROM_QUANTITIES``).
Every cost's value lies in [0, 1]: the reward lies in [-(sum of cost weights), bonus].
"""

from __future__ import annotations

import math

from diffdrive_gym.engine import robot_terms
from diffdrive_gym.engine.settings import NONNEGATIVE, Number
from diffdrive_gym.engine.terms import (
    ObservationTerm,
    RewardTerm,
    Setting,
    TerminationTerm,
    scaled,
    wheel_rate_per_scale,
)
from diffdrive_gym.simulation.codegen import kernel
from diffdrive_gym.tasks.parking.quantities import (
    GOAL_NAMES,
    GOAL_UNITS,
    POSITION_SCALE,
    QTY_ACHIEVED_COS_HEADING,
    QTY_ACHIEVED_SIN_HEADING,
    QTY_ACHIEVED_SPEED,
    QTY_ACHIEVED_X,
    QTY_ACHIEVED_Y,
    QTY_ACHIEVED_YAW_RATE,
    QTY_DESIRED_COS_HEADING,
    QTY_DESIRED_SIN_HEADING,
    QTY_DESIRED_SPEED,
    QTY_DESIRED_X,
    QTY_DESIRED_Y,
    QTY_DESIRED_YAW_RATE,
    QTY_GOAL_FORWARD,
    QTY_GOAL_LEFT,
    QTY_HEADING_ERROR,
    QTY_SPEED,
    QTY_YAW_RATE,
    SPEED_SCALE,
    YAW_RATE_SCALE,
)

# Goal-vector kernels (from the quantities alone) -------------------------------------------


@kernel()
def goal_distance(quantities):
    """m, the achieved position's distance from the desired one."""
    dx = (quantities[QTY_ACHIEVED_X] - quantities[QTY_DESIRED_X]) * POSITION_SCALE
    dy = (quantities[QTY_ACHIEVED_Y] - quantities[QTY_DESIRED_Y]) * POSITION_SCALE
    return math.sqrt(dx * dx + dy * dy)


@kernel()
def goal_heading_error(quantities):
    """rad, the achieved heading - the desired one, in [-pi, pi]."""
    c_a, s_a = quantities[QTY_ACHIEVED_COS_HEADING], quantities[QTY_ACHIEVED_SIN_HEADING]
    c_d, s_d = quantities[QTY_DESIRED_COS_HEADING], quantities[QTY_DESIRED_SIN_HEADING]
    return math.atan2(s_a * c_d - c_a * s_d, c_a * c_d + s_a * s_d)


@kernel()
def goal_speed_error(quantities):
    """m/s, the achieved forward speed - the desired one."""
    return (quantities[QTY_ACHIEVED_SPEED] - quantities[QTY_DESIRED_SPEED]) * SPEED_SCALE


@kernel()
def goal_yaw_rate_error(quantities):
    """rad/s, the achieved yaw rate - the desired one."""
    return (quantities[QTY_ACHIEVED_YAW_RATE] - quantities[QTY_DESIRED_YAW_RATE]) \
        * YAW_RATE_SCALE


# Observation kernels --------------------------------------------------------------------


@kernel()
def quantity_reading(s, p, settings, quantities, memory, action, slot, scale):
    """The quantity in slot ``slot`` / scale (its unit / the scale's); the goal vectors'
    components with scale 1 (float32, as the goal holds them)."""
    return quantities[int(slot)] / scale


@kernel()
def cos_goal_heading(s, p, settings, quantities, memory, action):
    """cos(theta_goal - theta)."""
    return math.cos(quantities[QTY_HEADING_ERROR])


@kernel()
def sin_goal_heading(s, p, settings, quantities, memory, action):
    """sin(theta_goal - theta), > 0 when the goal faces to the robot's left."""
    return -math.sin(quantities[QTY_HEADING_ERROR])


# Reward kernels ---------------------------------------------------------------------------


@kernel()
def distance_cost(s, p, settings, quantities, memory, action, length):
    """sqrt(d / (d + length)), d the distance (m) of the achieved position from the goal: 0
    there, about sqrt(d / length) near it (steep: exact parking pays), towards 1 far off"""
    d = goal_distance(quantities)
    return math.sqrt(d / (d + length))


@kernel()
def heading_cost(s, p, settings, quantities, memory, action):
    """abs(sin(psi / 2)), psi the achieved heading - the goal's: 0 aligned, 1 reversed"""
    return abs(math.sin(0.5 * goal_heading_error(quantities)))


@kernel()
def motion_cost(s, p, settings, quantities, memory, action, speed, yaw_rate):
    """1 - exp(-(abs(v - v*) / speed + abs(w - w*) / yaw_rate)): moving (v m/s, w rad/s)
    other than the goal asks (v* = w* = 0: stopped)"""
    return 1.0 - math.exp(-(abs(goal_speed_error(quantities)) / speed
                            + abs(goal_yaw_rate_error(quantities)) / yaw_rate))


# Termination kernels ----------------------------------------------------------------------


@kernel()
def parked(s, p, settings, quantities, memory, action, position, heading, speed, yaw_rate):
    """At the goal and stopped: distance <= position (m), abs(heading error) <= heading
    (rad), abs(v - v*) < speed (m/s) and abs(w - w*) < yaw_rate (rad/s)"""
    return (goal_distance(quantities) <= position
            and abs(goal_heading_error(quantities)) <= heading
            and abs(goal_speed_error(quantities)) < speed
            and abs(goal_yaw_rate_error(quantities)) < yaw_rate)


HELPERS = (goal_distance, goal_heading_error, goal_speed_error, goal_yaw_rate_error)
"""The goal-vector kernels the terms call."""

# Declarations ----------------------------------------------------------------------------

ROBOT_TERMS = (
    ObservationTerm("speed", quantity_reading, {"slot": QTY_SPEED, "scale": SPEED_SCALE},
                    "v / 2 m/s (measured wheel rates)", scaled),
    ObservationTerm("yaw_rate", quantity_reading,
                    {"slot": QTY_YAW_RATE, "scale": YAW_RATE_SCALE},
                    "theta' / 2 rad/s (measured wheel rates)", scaled),
    ObservationTerm("wheel_rate_1", robot_terms.wheel_rate_1_scaled, {"scale": SPEED_SCALE},
                    "phi1' / (2 m/s / r)", wheel_rate_per_scale),
    ObservationTerm("wheel_rate_2", robot_terms.wheel_rate_2_scaled, {"scale": SPEED_SCALE},
                    "phi2' / (2 m/s / r)", wheel_rate_per_scale),
    *robot_terms.CURRENTS_AND_LAST_COMMAND,
)
"""What the robot senses of itself (the ``observation`` of the goal env): no goal in it,
so a relabelled goal (HER) leaves it valid."""

GOAL_TERMS = tuple(
    ObservationTerm(f"{side}_{name}", quantity_reading, {"slot": slot, "scale": 1.0}, unit)
    for side, first in (("achieved", QTY_ACHIEVED_X), ("desired", QTY_DESIRED_X))
    for slot, (name, unit) in enumerate(zip(GOAL_NAMES, GOAL_UNITS, strict=True), start=first))
"""The ``achieved_goal`` then ``desired_goal`` components."""

FLAT_GOAL_TERMS = (
    ObservationTerm("goal_forward", quantity_reading,
                    {"slot": QTY_GOAL_FORWARD, "scale": POSITION_SCALE},
                    "goal ahead / 5 m", scaled),
    ObservationTerm("goal_left", quantity_reading,
                    {"slot": QTY_GOAL_LEFT, "scale": POSITION_SCALE},
                    "goal to the left / 5 m", scaled),
    ObservationTerm("cos_goal_heading", cos_goal_heading, {}, "cos(theta_goal - theta)"),
    ObservationTerm("sin_goal_heading", sin_goal_heading, {}, "sin(theta_goal - theta)"),
)
"""The goal in the robot's frame: the flat observation's goal (``observation_format``
"flat"), what a policy without HER learns from best."""

REWARD_TERMS = (
    RewardTerm("distance", distance_cost,
               Setting(1.0, "weight of the distance cost", NONNEGATIVE), "cost",
               {"length": Setting(1.0, "the distance cost's length scale, "
                                  "sqrt(d / (d + distance_length))", unit="m")}),
    RewardTerm("heading", heading_cost,
               Setting(0.3, "weight of the heading cost", NONNEGATIVE), "cost"),
    RewardTerm("motion", motion_cost,
               Setting(0.1, "weight of the motion cost", NONNEGATIVE), "cost",
               {"speed": Setting(0.5, "the motion cost's speed scale", unit="m/s",
                                 field="motion_speed_scale"),
                "yaw_rate": Setting(1.0, "the motion cost's yaw-rate scale", unit="rad/s",
                                    field="motion_yaw_rate_scale")}),
    RewardTerm("parked", None,
               Setting(10.0, "the bonus paid in the step the robot parks", NONNEGATIVE),
               "bonus", on="parked"),
)
"""The parking reward: - (distance + heading + motion costs) + a bonus on success."""

TERMINATION_TERMS = (
    TerminationTerm("parked", parked, {
        "position": Setting(0.05, "success: within this distance of the goal", unit="m",
                            field="position_tolerance"),
        "heading": Setting(math.radians(5.0), "success: within this heading of the goal",
                           Number(0.0, math.pi, lo_open=True), unit="rad",
                           field="heading_tolerance"),
        "speed": Setting(0.02, "success: forward speed below this", unit="m/s",
                         field="speed_tolerance"),
        "yaw_rate": Setting(0.05, "success: yaw rate below this", unit="rad/s",
                            field="yaw_rate_tolerance"),
    }, kind="success"),
)
"""The episode ends when the robot is parked (a success)."""
