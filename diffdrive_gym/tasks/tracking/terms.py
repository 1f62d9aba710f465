"""The tracking tasks' terms (line and path): observation, reward and termination kernels.

Each is a ``@kernel`` term function ``term(s, p, settings, errors, memory, action,
*params)`` (see :mod:`diffdrive_gym.engine.terms`); its docstring states its unit and is
what the MDP tables print.
"""

from __future__ import annotations

import math

from diffdrive_gym.engine.slots import (
    ACT_1,
    ACT_2,
    ERR_CROSS_TRACK,
    ERR_HEADING,
    ERR_SPEED,
    MEM_INTEGRAL,
    MEM_PREVIOUS_ACTION_1,
    MEM_PREVIOUS_ACTION_2,
    SET_V_REF,
)
from diffdrive_gym.simulation.codegen import kernel
from diffdrive_gym.simulation.layout import P_R, P_W, S_I1, S_I2, S_PHI1_DOT, S_PHI2_DOT

# Observation terms ---------------------------------------------------------------------

@kernel()
def cross_track_error(s, p, settings, errors, memory, action, scale):
    """Cross-track error e / scale (m / m), left of the reference > 0."""
    return errors[ERR_CROSS_TRACK] / scale


@kernel()
def sin_heading_error(s, p, settings, errors, memory, action):
    """sin(psi), psi = heading - reference heading (rad)."""
    return math.sin(errors[ERR_HEADING])


@kernel()
def cos_heading_error(s, p, settings, errors, memory, action):
    """cos(psi)."""
    return math.cos(errors[ERR_HEADING])


@kernel()
def speed_error(s, p, settings, errors, memory, action):
    """(v - v_ref) / v_ref, v the forward speed of the wheel-base centre (m/s)."""
    v_ref = settings[SET_V_REF]
    return (errors[ERR_SPEED] - v_ref) / v_ref


@kernel()
def yaw_rate(s, p, settings, errors, memory, action, scale):
    """theta' / scale (rad/s / rad/s), from the wheel rates: r (phi1' - phi2') / 2w."""
    rate = p[P_R] / (2.0 * p[P_W]) * (s[S_PHI1_DOT] - s[S_PHI2_DOT])
    return rate / scale


@kernel()
def wheel_rate_1(s, p, settings, errors, memory, action):
    """phi1' / (v_ref / r) (encoder of wheel 1)."""
    return s[S_PHI1_DOT] / (settings[SET_V_REF] / p[P_R])


@kernel()
def wheel_rate_2(s, p, settings, errors, memory, action):
    """phi2' / (v_ref / r) (encoder of wheel 2)."""
    return s[S_PHI2_DOT] / (settings[SET_V_REF] / p[P_R])


@kernel()
def current_1(s, p, settings, errors, memory, action, scale):
    """i1 / scale (A / A), motor 1 current."""
    return s[S_I1] / scale


@kernel()
def current_2(s, p, settings, errors, memory, action, scale):
    """i2 / scale (A / A), motor 2 current."""
    return s[S_I2] / scale


@kernel()
def previous_action_1(s, p, settings, errors, memory, action):
    """The action applied to motor 1 in the last step, in [-1, 1]."""
    return memory[MEM_PREVIOUS_ACTION_1]


@kernel()
def previous_action_2(s, p, settings, errors, memory, action):
    """The action applied to motor 2 in the last step, in [-1, 1]."""
    return memory[MEM_PREVIOUS_ACTION_2]


@kernel()
def cross_track_integral(s, p, settings, errors, memory, action, scale):
    """The env's integral of e dt / scale (m s / m s), anti-windup at +-integral_limit."""
    return memory[MEM_INTEGRAL] / scale


# Reward terms ----------------------------------------------------------------------------

@kernel()
def speed_gate(s, p, settings, errors, memory, action, width):
    """exp(-((v - v_ref) / (width v_ref))^2): about 1 at v_ref, exp(-16) parked (width 0.25)."""
    v_ref = settings[SET_V_REF]
    relative = (errors[ERR_SPEED] - v_ref) / (width * v_ref)
    return math.exp(-relative * relative)


@kernel()
def track_reward(s, p, settings, errors, memory, action, length):
    """exp(-abs(e) / length), e the cross-track error (m), length m"""
    return math.exp(-abs(errors[ERR_CROSS_TRACK]) / length)


@kernel()
def heading_reward(s, p, settings, errors, memory, action):
    """(1 + cos psi) / 2, psi the heading error."""
    return 0.5 * (1.0 + math.cos(errors[ERR_HEADING]))


@kernel()
def effort_penalty(s, p, settings, errors, memory, action):
    """(a1^2 + a2^2) / 2, in [0, 1]: the electrical effort of the applied action."""
    return 0.5 * (action[ACT_1] * action[ACT_1] + action[ACT_2] * action[ACT_2])


@kernel()
def action_rate_penalty(s, p, settings, errors, memory, action, scale):
    """1 - exp(-rate / scale), rate = (abs(a1 - a1_prev) + abs(a2 - a2_prev)) / 2 per step.

    In [0, 1): how much the commanded action changed since the last step."""
    rate = 0.5 * (abs(action[ACT_1] - memory[MEM_PREVIOUS_ACTION_1])
                  + abs(action[ACT_2] - memory[MEM_PREVIOUS_ACTION_2]))
    return 1.0 - math.exp(-rate / scale)


# Termination terms ---------------------------------------------------------------------

@kernel()
def off_track(s, p, settings, errors, memory, action, limit):
    """abs(e) > limit (m)"""
    return abs(errors[ERR_CROSS_TRACK]) > limit


@kernel()
def heading_off(s, p, settings, errors, memory, action, limit):
    """abs(psi) > limit (rad)"""
    return abs(errors[ERR_HEADING]) > limit
