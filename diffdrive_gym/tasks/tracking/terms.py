"""The tracking tasks' terms (line and path): their kernels and their declarations.

Each kernel is a ``@kernel`` term function ``term(s, p, settings, quantities, memory,
action, *params)`` (see :mod:`diffdrive_gym.engine.terms`); its docstring states its unit
and is what the MDP tables print. Each declaration below names a kernel and the settings
it reads (``Setting``: a field of every tracking task, with its check and doc), and the
tuples at the end are the tracking tasks' observation, reward and termination terms, in
order. A new term for the tracking tasks is a kernel, a declaration and its place in a
tuple, all in this file.
"""

from __future__ import annotations

import math

from diffdrive_gym.engine import robot_terms
from diffdrive_gym.engine.settings import FRACTION, NONNEGATIVE, Number
from diffdrive_gym.engine.terms import (
    ObservationTerm,
    RewardTerm,
    Setting,
    TerminationTerm,
    relative_speed,
    scaled,
    wheel_rate,
)
from diffdrive_gym.simulation.codegen import kernel
from diffdrive_gym.simulation.layout import P_R, S_PHI1_DOT, S_PHI2_DOT
from diffdrive_gym.tasks.tracking.quantities import (
    MEM_CROSS_TRACK_INTEGRAL,
    QTY_CROSS_TRACK_ERROR,
    QTY_HEADING_ERROR,
    QTY_SPEED,
    SET_V_REF,
)

INTEGRAL_LIMIT = 2.0
"""m s, anti-windup bound of the env's cross-track integral."""
CROSS_TRACK_SCALE = 0.5  # m
CURRENT_SCALE = robot_terms.CURRENT_SCALE  # A
YAW_RATE_SCALE = 1.0  # rad/s
INTEGRAL_SCALE = 1.0  # m s
TRACK_LENGTH = 0.05  # m, r_track = exp(-|e| / 0.05)
APPROACH_LENGTH = 0.5  # m, r_approach = exp(-|e| / 0.5) when approach_weight > 0
SPEED_WIDTH = 0.25  # of v_ref, r_speed = exp(-((v - v_ref) / (0.25 v_ref))^2)
ACTION_RATE_SCALE = 0.1
"""Per-step change of the action at which the action-rate penalty reaches 1 - 1/e."""

# Observation kernels -------------------------------------------------------------------


@kernel()
def cross_track_error(s, p, settings, quantities, memory, action, scale):
    """Cross-track error e / scale (m / m), left of the reference > 0."""
    return quantities[QTY_CROSS_TRACK_ERROR] / scale


@kernel()
def sin_heading_error(s, p, settings, quantities, memory, action):
    """sin(psi), psi = heading - reference heading (rad)."""
    return math.sin(quantities[QTY_HEADING_ERROR])


@kernel()
def cos_heading_error(s, p, settings, quantities, memory, action):
    """cos(psi)."""
    return math.cos(quantities[QTY_HEADING_ERROR])


@kernel()
def speed_error(s, p, settings, quantities, memory, action):
    """(v - v_ref) / v_ref, v the forward speed of the wheel-base centre (m/s)."""
    v_ref = settings[SET_V_REF]
    return (quantities[QTY_SPEED] - v_ref) / v_ref


@kernel()
def wheel_rate_1(s, p, settings, quantities, memory, action):
    """phi1' / (v_ref / r) (encoder of wheel 1)."""
    return s[S_PHI1_DOT] / (settings[SET_V_REF] / p[P_R])


@kernel()
def wheel_rate_2(s, p, settings, quantities, memory, action):
    """phi2' / (v_ref / r) (encoder of wheel 2)."""
    return s[S_PHI2_DOT] / (settings[SET_V_REF] / p[P_R])


@kernel()
def cross_track_integral(s, p, settings, quantities, memory, action, scale):
    """The env's integral of e dt / scale (m s / m s), anti-windup at +-integral_limit."""
    return memory[MEM_CROSS_TRACK_INTEGRAL] / scale


# Reward kernels --------------------------------------------------------------------------


@kernel()
def speed_gate(s, p, settings, quantities, memory, action, width):
    """exp(-((v - v_ref) / (width v_ref))^2): about 1 at v_ref, exp(-16) parked (width 0.25)."""
    v_ref = settings[SET_V_REF]
    relative = (quantities[QTY_SPEED] - v_ref) / (width * v_ref)
    return math.exp(-relative * relative)


@kernel()
def track_reward(s, p, settings, quantities, memory, action, length):
    """exp(-abs(e) / length), e the cross-track error (m), length m"""
    return math.exp(-abs(quantities[QTY_CROSS_TRACK_ERROR]) / length)


@kernel()
def heading_reward(s, p, settings, quantities, memory, action):
    """(1 + cos psi) / 2, psi the heading error."""
    return 0.5 * (1.0 + math.cos(quantities[QTY_HEADING_ERROR]))


# Termination kernels ---------------------------------------------------------------------


@kernel()
def off_track(s, p, settings, quantities, memory, action, limit):
    """abs(e) > limit (m)"""
    return abs(quantities[QTY_CROSS_TRACK_ERROR]) > limit


@kernel()
def heading_off(s, p, settings, quantities, memory, action, limit):
    """abs(psi) > limit (rad)"""
    return abs(quantities[QTY_HEADING_ERROR]) > limit


# Declarations ----------------------------------------------------------------------------

OBSERVATION_TERMS = (
    ObservationTerm("cross_track_error", cross_track_error, {"scale": CROSS_TRACK_SCALE},
                    "e / 0.5 m", scaled),
    ObservationTerm("sin_heading_error", sin_heading_error, {}, "sin psi"),
    ObservationTerm("cos_heading_error", cos_heading_error, {}, "cos psi"),
    ObservationTerm("speed_error", speed_error, {}, "(v - v_ref) / v_ref", relative_speed),
    ObservationTerm("yaw_rate", robot_terms.yaw_rate, {"scale": YAW_RATE_SCALE},
                    "theta' / 1 rad/s", scaled),
    ObservationTerm("wheel_rate_1", wheel_rate_1, {}, "phi1' / (v_ref / r)", wheel_rate),
    ObservationTerm("wheel_rate_2", wheel_rate_2, {}, "phi2' / (v_ref / r)", wheel_rate),
    *robot_terms.CURRENTS_AND_LAST_COMMAND,
    ObservationTerm("cross_track_integral", cross_track_integral, {"scale": INTEGRAL_SCALE},
                    "int e dt / 1 m s, within +-2 m s", scaled),
)
"""The tracking tasks' observation, component by component."""

REWARD_TERMS = (
    RewardTerm("speed", speed_gate, 1.0, "gate", {"width": SPEED_WIDTH}),
    RewardTerm("track", track_reward,
               Setting(0.7, "weight of the tracking reward", NONNEGATIVE), "sum",
               {"length": Setting(TRACK_LENGTH, "the tracking reward's length scale, "
                                  "exp(-abs(e) / track_length)", unit="m")}),
    RewardTerm("heading", heading_reward,
               Setting(0.3, "weight of the heading reward", NONNEGATIVE), "sum"),
    RewardTerm("approach", track_reward,
               Setting(0.0, "weight of a second, wide tracking reward that still rises where "
                       "a sharp track_length gives none (0: no such term)", NONNEGATIVE),
               "sum", {"length": Setting(APPROACH_LENGTH, "the approach reward's length "
                                         "scale, exp(-abs(e) / approach_length)", unit="m")},
               optional=True),
    RewardTerm("effort", robot_terms.effort_penalty,
               Setting(0.1, "weight of the effort penalty", FRACTION), "penalty"),
    RewardTerm("action_rate", robot_terms.action_rate_penalty,
               Setting(0.0, "weight of the action-rate penalty (0: no such term)", FRACTION),
               "penalty", {"scale": Setting(ACTION_RATE_SCALE, "the per-step action change "
                                            "at which the action-rate penalty is 1 - 1/e")},
               optional=True),
)
"""The tracking tasks' reward: speed gate * (track + heading [+ approach]) * (1 - effort)
[* (1 - action rate)]."""

TERMINATION_TERMS = (
    TerminationTerm("cross_track_error", off_track,
                    {"limit": Setting(2.0, "terminate beyond this abs(cross-track error)",
                                      unit="m", field="max_cross_track")}),
    TerminationTerm("heading_error", heading_off,
                    {"limit": Setting(math.pi / 2, "terminate beyond this abs(heading "
                                      "error)", Number(0.0, lo_open=True), unit="rad",
                                      field="max_heading_error")}),
)
"""Reasons to end a tracking episode early, in order of precedence."""
