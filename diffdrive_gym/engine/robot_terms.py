"""Term kernels about the robot itself, the same in every task: its sensors (currents,
yaw rate from the encoders), the last command, and the effort and smoothness of the
commands. Each is a term function ``term(s, p, settings, quantities, memory, action,
*params)`` (see :mod:`diffdrive_gym.engine.terms`); a task lists the ones it uses, and
:data:`CURRENTS_AND_LAST_COMMAND` declares the observation terms every task shares.
"""

from __future__ import annotations

import math

from diffdrive_gym.engine.slots import ACT_1, ACT_2, MEM_PREVIOUS_ACTION_1, MEM_PREVIOUS_ACTION_2
from diffdrive_gym.engine.terms import ObservationTerm, scaled, unscaled
from diffdrive_gym.simulation.codegen import kernel
from diffdrive_gym.simulation.layout import P_R, P_W, S_I1, S_I2, S_PHI1_DOT, S_PHI2_DOT

# Observation terms ---------------------------------------------------------------------


@kernel()
def yaw_rate(s, p, settings, quantities, memory, action, scale):
    """theta' / scale (rad/s / rad/s), from the wheel rates: r (phi1' - phi2') / 2w."""
    rate = p[P_R] / (2.0 * p[P_W]) * (s[S_PHI1_DOT] - s[S_PHI2_DOT])
    return rate / scale


@kernel()
def wheel_rate_1_scaled(s, p, settings, quantities, memory, action, scale):
    """phi1' / (scale / r) (encoder of wheel 1; scale m/s)."""
    return s[S_PHI1_DOT] / (scale / p[P_R])


@kernel()
def wheel_rate_2_scaled(s, p, settings, quantities, memory, action, scale):
    """phi2' / (scale / r) (encoder of wheel 2; scale m/s)."""
    return s[S_PHI2_DOT] / (scale / p[P_R])


@kernel()
def current_1(s, p, settings, quantities, memory, action, scale):
    """i1 / scale (A / A), motor 1 current."""
    return s[S_I1] / scale


@kernel()
def current_2(s, p, settings, quantities, memory, action, scale):
    """i2 / scale (A / A), motor 2 current."""
    return s[S_I2] / scale


@kernel()
def previous_action_1(s, p, settings, quantities, memory, action):
    """The action applied to motor 1 in the last step, in [-1, 1]."""
    return memory[MEM_PREVIOUS_ACTION_1]


@kernel()
def previous_action_2(s, p, settings, quantities, memory, action):
    """The action applied to motor 2 in the last step, in [-1, 1]."""
    return memory[MEM_PREVIOUS_ACTION_2]


# Reward terms ----------------------------------------------------------------------------


@kernel()
def effort_penalty(s, p, settings, quantities, memory, action):
    """(a1^2 + a2^2) / 2, in [0, 1]: the electrical effort of the applied action."""
    return 0.5 * (action[ACT_1] * action[ACT_1] + action[ACT_2] * action[ACT_2])


@kernel()
def action_rate_penalty(s, p, settings, quantities, memory, action, scale):
    """1 - exp(-rate / scale), rate = (abs(a1 - a1_prev) + abs(a2 - a2_prev)) / 2 per step.

    In [0, 1): how much the commanded action changed since the last step."""
    rate = 0.5 * (abs(action[ACT_1] - memory[MEM_PREVIOUS_ACTION_1])
                  + abs(action[ACT_2] - memory[MEM_PREVIOUS_ACTION_2]))
    return 1.0 - math.exp(-rate / scale)


CURRENT_SCALE = 100.0
"""A, the motor-current observations' scale (a +-100 A sensor)."""

CURRENTS_AND_LAST_COMMAND = (
    ObservationTerm("current_1", current_1, {"scale": CURRENT_SCALE}, "i1 / 100 A", scaled),
    ObservationTerm("current_2", current_2, {"scale": CURRENT_SCALE}, "i2 / 100 A", scaled),
    ObservationTerm("previous_action_1", previous_action_1, {}, "a1 (last step)", unscaled),
    ObservationTerm("previous_action_2", previous_action_2, {}, "a2 (last step)", unscaled),
)
"""The motor currents and the last commanded action, as every task observes them."""
