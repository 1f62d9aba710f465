"""The env's compiled step, the same for every task: actuation, physics, sensing, then the
task's parts.

Plain Python compiled by :mod:`diffdrive_gym.simulation.codegen` with the core's RK4 kernels and the
task-specific functions that :mod:`diffdrive_gym.engine.assemble` generates from the task's
terms (``reference_errors``, ``observe_robot``, ``reward_robot``, ``status_robot``), so
one call advances the whole batch.

Arrays (row j = robot j; slots in :mod:`diffdrive_gym.engine.slots`): states (n, 9),
actions (n, 2), params (n, 11), settings (n, N_SETTINGS), q (n, n_q) the terms' own
settings and weights, geometry (n, g) the reference rows, memory (n, N_MEMORY + 2 d)
with d the longest action delay, noise (n,) uint64 sensor-noise generator states,
obs (n, n_obs) float32, reward (n,), reward_terms (n, n_reward_terms), status (n,)
int64, errors (n, N_ERRORS) the true errors, elapsed (n,) int64 steps since reset,
active (n,) bool: the rows to step (the others, e.g. rows about to be reset, are left
alone and their actions are not read).

Per robot and step: the commanded action (clipped to [-1, 1]) joins the delay queue and
the action due now is applied as volts; RK4 advances the state; the reference gives the
true errors, from which reward and termination are computed; the sensors (encoder
quantisation, Gaussian noise) give the measured state and errors, from which the env's
cross-track integral and the observation are computed.
"""

from __future__ import annotations

import math

import numpy as np

from diffdrive_gym.engine.slots import (
    ACT_1,
    ACT_2,
    ERR_CROSS_TRACK,
    ERR_HEADING,
    ERR_SPEED,
    MEM_DELAY,
    MEM_ENCODER_1,
    MEM_ENCODER_2,
    MEM_INTEGRAL,
    MEM_PREVIOUS_ACTION_1,
    MEM_PREVIOUS_ACTION_2,
    N_ERRORS,
    N_MEMORY,
    SET_CONTROL_DT,
    SET_ENCODER_TICKS,
    SET_INTEGRAL_LIMIT,
    SET_NOISE_CROSS_TRACK,
    SET_NOISE_CURRENT,
    SET_NOISE_HEADING,
    SET_NOISE_ON,
    SET_NOISE_WHEEL_RATE,
    SET_V_MAX,
)
from diffdrive_gym.simulation.codegen import kernel
from diffdrive_gym.simulation.core import rk4_step
from diffdrive_gym.simulation.generated import (
    N_CONSTANTS,
    STATUS_NON_FINITE,
    constants,
    observe_robot,
    reference_errors,
    reward_robot,
    status_robot,
)
from diffdrive_gym.simulation.layout import (
    N_STATES,
    P_R,
    S_I1,
    S_I2,
    S_PHI1,
    S_PHI1_DOT,
    S_PHI2,
    S_PHI2_DOT,
    V_1,
    V_2,
)

WORK_LENGTH = 7 * N_STATES + N_ERRORS + 6
"""Length of the step's scratch vector ``work`` before the model's N_CONSTANTS."""


@kernel()
def clip(value, bound):
    """value clipped to [-bound, bound]."""
    return min(max(value, -bound), bound)


@kernel()
def measure(s, p, geometry, memory, errors):
    """The reference's errors and the forward speed r (phi1' + phi2') / 2 (m/s)."""
    reference_errors(s, p, geometry, memory, errors)
    errors[ERR_SPEED] = 0.5 * p[P_R] * (s[S_PHI1_DOT] + s[S_PHI2_DOT])


@kernel()
def next_uniform(noise, j):
    """The next number in (0, 1] of robot j's splitmix64 generator (state noise[j])."""
    z = noise[j] + np.uint64(0x9E3779B97F4A7C15)
    noise[j] = z
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    z = z ^ (z >> np.uint64(31))
    return (float(z >> np.uint64(11)) + 1.0) * (1.0 / 9007199254740992.0)


@kernel()
def next_gaussian(noise, j):
    """A standard normal number from robot j's generator (Box-Muller)."""
    radius = math.sqrt(-2.0 * math.log(next_uniform(noise, j)))
    return radius * math.cos(2.0 * math.pi * next_uniform(noise, j))


@kernel()
def sense(s, p, settings, errors, memory, noise, j, stepped, measured_s, measured_e):
    """What the sensors report: measured_s (9,) and measured_e (N_ERRORS,) are the true
    state and errors with the wheel rates from quantised encoder counts (if
    SET_ENCODER_TICKS > 0; at reset, from rest: 0) and Gaussian noise on the cross-track
    error, heading error, wheel rates and currents (if SET_NOISE_ON); the speed is then
    recomputed from the measured wheel rates."""
    for m in range(N_STATES):
        measured_s[m] = s[m]
    for m in range(N_ERRORS):
        measured_e[m] = errors[m]
    changed = False
    ticks = settings[SET_ENCODER_TICKS]
    if ticks > 0.0:
        per_radian = ticks / (2.0 * math.pi)
        count_1 = math.floor(s[S_PHI1] * per_radian)
        count_2 = math.floor(s[S_PHI2] * per_radian)
        if stepped:
            elapsed = per_radian * settings[SET_CONTROL_DT]
            measured_s[S_PHI1_DOT] = (count_1 - memory[MEM_ENCODER_1]) / elapsed
            measured_s[S_PHI2_DOT] = (count_2 - memory[MEM_ENCODER_2]) / elapsed
        else:
            measured_s[S_PHI1_DOT] = 0.0
            measured_s[S_PHI2_DOT] = 0.0
        memory[MEM_ENCODER_1] = count_1
        memory[MEM_ENCODER_2] = count_2
        changed = True
    if settings[SET_NOISE_ON] > 0.0:
        measured_e[ERR_CROSS_TRACK] += settings[SET_NOISE_CROSS_TRACK] * next_gaussian(noise, j)
        measured_e[ERR_HEADING] += settings[SET_NOISE_HEADING] * next_gaussian(noise, j)
        measured_s[S_PHI1_DOT] += settings[SET_NOISE_WHEEL_RATE] * next_gaussian(noise, j)
        measured_s[S_PHI2_DOT] += settings[SET_NOISE_WHEEL_RATE] * next_gaussian(noise, j)
        measured_s[S_I1] += settings[SET_NOISE_CURRENT] * next_gaussian(noise, j)
        measured_s[S_I2] += settings[SET_NOISE_CURRENT] * next_gaussian(noise, j)
        changed = True
    if changed:
        measured_e[ERR_SPEED] = 0.5 * p[P_R] * (measured_s[S_PHI1_DOT] + measured_s[S_PHI2_DOT])


@kernel()
def delayed(memory, command, applied):
    """Queue the commanded action (2,) and write the action due now into applied (2,):
    with delay k = memory[MEM_DELAY] > 0, the one commanded k steps ago."""
    k = int(memory[MEM_DELAY])
    if k == 0:
        applied[ACT_1] = command[ACT_1]
        applied[ACT_2] = command[ACT_2]
        return
    applied[ACT_1] = memory[N_MEMORY + ACT_1]
    applied[ACT_2] = memory[N_MEMORY + ACT_2]
    for i in range(k - 1):
        memory[N_MEMORY + 2 * i + ACT_1] = memory[N_MEMORY + 2 * (i + 1) + ACT_1]
        memory[N_MEMORY + 2 * i + ACT_2] = memory[N_MEMORY + 2 * (i + 1) + ACT_2]
    memory[N_MEMORY + 2 * (k - 1) + ACT_1] = command[ACT_1]
    memory[N_MEMORY + 2 * (k - 1) + ACT_2] = command[ACT_2]


@kernel("void(float64[:, ::1], float64[:, ::1], float64[:, ::1], float64[:, ::1], "
        "float64[:, ::1], float64[:, ::1], uint64[::1], float32[:, ::1], float64[:, ::1], "
        "int64[::1])")
def observe_rows(states, params, settings, q, geometry, memory, noise, obs, errors, rows):
    """Errors and observations of the robots in ``rows`` (after they were reset)."""
    action = np.zeros(2)
    measured_s = np.empty(N_STATES)
    measured_e = np.empty(N_ERRORS)
    for j in rows:
        measure(states[j], params[j], geometry[j], memory[j], errors[j])
        sense(states[j], params[j], settings[j], errors[j], memory[j], noise, j, False,
              measured_s, measured_e)
        observe_robot(measured_s, params[j], settings[j], measured_e, memory[j], action, q[j],
                      obs[j])


@kernel("int64(float64[:, ::1], float64[:, ::1], float64[:, ::1], float64[:, ::1], "
        "float64[:, ::1], float64[:, ::1], int64, float64[:, ::1], uint64[::1], "
        "float32[:, ::1], float64[::1], float64[:, ::1], int64[::1], float64[:, ::1], "
        "int64[::1], boolean[::1], float64[::1])")
def step_batch(states, actions, params, settings, q, geometry, n_sub, memory, noise, obs,
               reward, reward_terms, status, errors, elapsed, active, work):
    """One control step of every active robot. Returns 0, or 1 + the first active row
    whose action is not finite (and then changes nothing). Actions are clipped to
    [-1, 1] and scaled by v_max; a robot whose state stops being finite is held at its
    last finite state and gets status STATUS_NON_FINITE."""
    n = states.shape[0]
    for j in range(n):
        if active[j] and not (math.isfinite(actions[j, ACT_1])
                              and math.isfinite(actions[j, ACT_2])):
            return 1 + j
    # Scratch vectors as views of ``work`` (allocated once by the batch, WORK_LENGTH +
    # N_CONSTANTS long): allocating them per call costs more than a one-robot step.
    scratch = work[:6 * N_STATES].reshape((6, N_STATES))
    measured_s = work[6 * N_STATES:7 * N_STATES]
    measured_e = work[7 * N_STATES:7 * N_STATES + N_ERRORS]
    at = 7 * N_STATES + N_ERRORS
    volts, action, applied = work[at:at + 2], work[at + 2:at + 4], work[at + 4:at + 6]
    c = work[at + 6:at + 6 + N_CONSTANTS]
    for j in range(n):
        if not active[j]:
            continue
        s, m_j, settings_j, q_j = states[j], memory[j], settings[j], q[j]
        control_dt = settings_j[SET_CONTROL_DT]
        v_max = settings_j[SET_V_MAX]
        h = control_dt / n_sub
        action[ACT_1] = clip(actions[j, ACT_1], 1.0)
        action[ACT_2] = clip(actions[j, ACT_2], 1.0)
        delayed(m_j, action, applied)
        volts[V_1] = applied[ACT_1] * v_max
        volts[V_2] = applied[ACT_2] * v_max
        for m in range(N_STATES):  # element by element: numba compiles an array copy slowly
            scratch[5, m] = s[m]
        constants(params[j], c)
        for _ in range(n_sub):
            rk4_step(s, volts, c, h, scratch[0], scratch[1], scratch[2], scratch[3],
                     scratch[4])
        finite = True
        for m in range(N_STATES):
            finite = finite and math.isfinite(s[m])
        if not finite:
            for m in range(N_STATES):  # keep the last finite state
                s[m] = scratch[5, m]
        measure(s, params[j], geometry[j], m_j, errors[j])
        if finite:
            reward[j] = reward_robot(s, params[j], settings_j, errors[j], m_j, action, q_j,
                                     reward_terms[j])
            status[j] = status_robot(s, params[j], settings_j, errors[j], m_j, action, q_j)
        else:
            reward[j] = 0.0
            reward_terms[j, :] = 0.0
            status[j] = STATUS_NON_FINITE
        seen_s, seen_e = s, errors[j]  # ideal sensors: the truth, no copy
        if settings_j[SET_NOISE_ON] > 0.0 or settings_j[SET_ENCODER_TICKS] > 0.0:
            sense(s, params[j], settings_j, errors[j], m_j, noise, j, True, measured_s,
                  measured_e)
            seen_s, seen_e = measured_s, measured_e
        m_j[MEM_INTEGRAL] = clip(m_j[MEM_INTEGRAL] + seen_e[ERR_CROSS_TRACK] * control_dt,
                                 settings_j[SET_INTEGRAL_LIMIT])
        m_j[MEM_PREVIOUS_ACTION_1] = action[ACT_1]
        m_j[MEM_PREVIOUS_ACTION_2] = action[ACT_2]
        observe_robot(seen_s, params[j], settings_j, seen_e, m_j, action, q_j, obs[j])
        elapsed[j] += 1
    return 0
