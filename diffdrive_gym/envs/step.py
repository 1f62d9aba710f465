"""The env's compiled step, the same for every task: physics, then the task's parts.

Plain Python compiled by :mod:`diffdrive_gym.codegen` with the core's RK4 kernels and the
task-specific functions that :mod:`diffdrive_gym.envs.assemble` generates from the task's
terms (``reference_errors``, ``observe_robot``, ``reward_robot``, ``status_robot``), so
one call advances the whole batch.

Arrays (row j = robot j; slots in :mod:`diffdrive_gym.envs.slots`): states (n, 9),
actions (n, 2), params (n, 11), settings (n, N_SETTINGS), q (n, n_q) the terms' own
settings and weights, geometry (n, g) the reference rows, memory (n, N_MEMORY),
obs (n, n_obs) float32, reward (n,), reward_terms (n, n_reward_terms), status (n,)
int64, errors (n, N_ERRORS), elapsed (n,) int64 steps since reset, active (n,) bool:
the rows to step (the others, e.g. rows about to be reset, are left alone and their
actions are not read).
"""

from __future__ import annotations

import math

import numpy as np

from diffdrive_gym.codegen import kernel
from diffdrive_gym.core import rk4_step
from diffdrive_gym.envs.slots import (
    ACT_1,
    ACT_2,
    ERR_CROSS_TRACK,
    ERR_SPEED,
    MEM_INTEGRAL,
    MEM_PREVIOUS_ACTION_1,
    MEM_PREVIOUS_ACTION_2,
    SET_CONTROL_DT,
    SET_INTEGRAL_LIMIT,
    SET_V_MAX,
)
from diffdrive_gym.generated import (
    N_CONSTANTS,
    STATUS_NON_FINITE,
    constants,
    observe_robot,
    reference_errors,
    reward_robot,
    status_robot,
)
from diffdrive_gym.layout import N_STATES, P_R, S_PHI1_DOT, S_PHI2_DOT, V_1, V_2


@kernel()
def clip(value, bound):
    """value clipped to [-bound, bound]."""
    return min(max(value, -bound), bound)


@kernel()
def measure(s, p, geometry, memory, errors):
    """The reference's errors and the forward speed r (phi1' + phi2') / 2 (m/s)."""
    reference_errors(s, p, geometry, memory, errors)
    errors[ERR_SPEED] = 0.5 * p[P_R] * (s[S_PHI1_DOT] + s[S_PHI2_DOT])


@kernel("void(float64[:, ::1], float64[:, ::1], float64[:, ::1], float64[:, ::1], "
        "float64[:, ::1], float64[:, ::1], float32[:, ::1], float64[:, ::1], int64[::1])")
def observe_rows(states, params, settings, q, geometry, memory, obs, errors, rows):
    """Errors and observations of the robots in ``rows`` (after they were reset)."""
    action = np.zeros(2)
    for j in rows:
        measure(states[j], params[j], geometry[j], memory[j], errors[j])
        observe_robot(states[j], params[j], settings[j], errors[j], memory[j], action, q[j],
                      obs[j])


@kernel("int64(float64[:, ::1], float64[:, ::1], float64[:, ::1], float64[:, ::1], "
        "float64[:, ::1], float64[:, ::1], int64, float64[:, ::1], float32[:, ::1], float64[::1], "
        "float64[:, ::1], int64[::1], float64[:, ::1], int64[::1], boolean[::1])")
def step_batch(states, actions, params, settings, q, geometry, n_sub, memory, obs, reward,
               reward_terms, status, errors, elapsed, active):
    """One control step of every active robot. Returns 0, or 1 + the first active row
    whose action is not finite (and then changes nothing). Actions are clipped to
    [-1, 1] and scaled by v_max; a robot whose state stops being finite is held at its
    last finite state and gets status n_terminations + 1 (``non_finite_state``)."""
    n = states.shape[0]
    for j in range(n):
        if active[j] and not (math.isfinite(actions[j, ACT_1])
                              and math.isfinite(actions[j, ACT_2])):
            return 1 + j
    scratch = np.empty((6, N_STATES))
    volts = np.empty(2)
    action = np.empty(2)
    c = np.empty(N_CONSTANTS)
    for j in range(n):
        if not active[j]:
            continue
        s, m_j, settings_j, q_j = states[j], memory[j], settings[j], q[j]
        control_dt = settings_j[SET_CONTROL_DT]
        v_max = settings_j[SET_V_MAX]
        h = control_dt / n_sub
        action[ACT_1] = clip(actions[j, ACT_1], 1.0)
        action[ACT_2] = clip(actions[j, ACT_2], 1.0)
        volts[V_1] = action[ACT_1] * v_max
        volts[V_2] = action[ACT_2] * v_max
        scratch[5] = s
        constants(params[j], c)
        for _ in range(n_sub):
            rk4_step(s, volts, c, h, scratch[0], scratch[1], scratch[2], scratch[3],
                     scratch[4])
        finite = True
        for m in range(N_STATES):
            finite = finite and math.isfinite(s[m])
        if not finite:
            s[:] = scratch[5]  # keep the last finite state
        measure(s, params[j], geometry[j], m_j, errors[j])
        if finite:
            reward[j] = reward_robot(s, params[j], settings_j, errors[j], m_j, action, q_j,
                                     reward_terms[j])
            status[j] = status_robot(s, params[j], settings_j, errors[j], m_j, action, q_j)
        else:
            reward[j] = 0.0
            reward_terms[j, :] = 0.0
            status[j] = STATUS_NON_FINITE
        m_j[MEM_INTEGRAL] = clip(m_j[MEM_INTEGRAL] + errors[j, ERR_CROSS_TRACK] * control_dt,
                                 settings_j[SET_INTEGRAL_LIMIT])
        m_j[MEM_PREVIOUS_ACTION_1] = action[ACT_1]
        m_j[MEM_PREVIOUS_ACTION_2] = action[ACT_2]
        observe_robot(s, params[j], settings_j, errors[j], m_j, action, q_j, obs[j])
        elapsed[j] += 1
    return 0
