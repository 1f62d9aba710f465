"""The env's compiled step, the same for every task: actuation, physics, sensing, then the
task's parts.

Plain Python compiled by :mod:`diffdrive_gym.simulation.codegen` with the core's RK4
kernels and the task-specific functions that :mod:`diffdrive_gym.engine.assemble`
generates from the task's declarations (``task_measure``, ``task_derive``,
``task_remember``, ``task_quantity_noise``, ``observe_robot``, ``status_robot``,
``reward_robot``), so one call advances the whole batch.

Arrays (row j = robot j; slots in :mod:`diffdrive_gym.engine.slots` and the task's):
states (n, 9), actions (n, 2), params (n, 11), settings (n, N_SETTINGS),
term_settings (n, n_t) the terms' own settings and weights, geometry (n, g) the
reference or goal rows, memory (n, N_MEMORY + 2 d) with d the longest action delay,
noise (n,) uint64 sensor-noise generator states, obs (n, n_obs) float32, reward (n,),
reward_terms (n, n_reward_terms), status (n,) int64, quantities (n, N_QUANTITIES) the
true quantities, elapsed (n,) int64 steps since reset, active (n,) bool: the rows to step
(the others, e.g. rows about to be reset, are left alone and their actions are not read).

Per robot and step: the commanded action (clipped to [-1, 1]) joins the delay queue and
the action due now is applied as volts; RK4 advances the state; the task measures its
true quantities, from which termination and reward are computed; the sensors (encoder
quantisation, Gaussian noise on the robot's sensors and the task's measured quantities)
give the measured state and quantities, from which the task's memory and the
observation are computed. After a reset the same entry point, with ``observe_only``,
measures, senses and observes the reset robots without stepping them.
"""

from __future__ import annotations

import math

import numpy as np

from diffdrive_gym.engine.generated import (
    N_MEMORY,
    N_QUANTITIES,
    STATUS_NON_FINITE,
    observe_robot,
    reward_robot,
    status_robot,
    task_derive,
    task_measure,
    task_quantity_noise,
    task_remember,
)
from diffdrive_gym.engine.slots import (
    ACT_1,
    ACT_2,
    MEM_DELAY,
    MEM_ENCODER_1,
    MEM_ENCODER_2,
    MEM_PREVIOUS_ACTION_1,
    MEM_PREVIOUS_ACTION_2,
    SET_CONTROL_DT,
    SET_ENCODER_TICKS,
    SET_NOISE_CURRENTS,
    SET_NOISE_ON,
    SET_NOISE_WHEEL_RATES,
    SET_V_MAX,
)
from diffdrive_gym.simulation.codegen import kernel
from diffdrive_gym.simulation.core import rk4_step
from diffdrive_gym.simulation.generated import N_CONSTANTS, constants
from diffdrive_gym.simulation.layout import (
    N_STATES,
    S_I1,
    S_I2,
    S_PHI1,
    S_PHI1_DOT,
    S_PHI2,
    S_PHI2_DOT,
    V_1,
    V_2,
)


def work_length(n_quantities: int, n_constants: int) -> int:
    """Length of the step's scratch vector ``work`` for a task (see ``step_batch``)."""
    return 7 * N_STATES + n_quantities + 6 + n_constants


@kernel()
def clip(value, bound):
    """value clipped to [-bound, bound]."""
    return min(max(value, -bound), bound)


@kernel()
def nothing_derived(s, p, quantities):
    """A task with no quantities computed from the state alone."""
    return


@kernel()
def nothing_remembered(s, p, settings, quantities, memory):
    """A task that keeps no memory of its own."""
    return


@kernel()
def measure(s, p, settings, geometry, memory, quantities):
    """The task's true quantities: its geometry's, then those of the state alone."""
    task_measure(s, p, settings, geometry, memory, quantities)
    task_derive(s, p, quantities)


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
def sense(s, p, settings, quantities, memory, noise, j, stepped, measured_s, measured_q):
    """What the sensors report: measured_s (9,) and measured_q (N_QUANTITIES,) are the true
    state and quantities with the wheel rates from quantised encoder counts (if
    SET_ENCODER_TICKS > 0; at reset, from rest: 0) and Gaussian noise (if SET_NOISE_ON) on
    the task's measured quantities, then on the wheel rates and the currents; the
    quantities of the state alone are then recomputed from the measured state."""
    for m in range(N_STATES):
        measured_s[m] = s[m]
    for m in range(N_QUANTITIES):
        measured_q[m] = quantities[m]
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
        task_quantity_noise(settings, measured_q, noise, j)
        measured_s[S_PHI1_DOT] += settings[SET_NOISE_WHEEL_RATES] * next_gaussian(noise, j)
        measured_s[S_PHI2_DOT] += settings[SET_NOISE_WHEEL_RATES] * next_gaussian(noise, j)
        measured_s[S_I1] += settings[SET_NOISE_CURRENTS] * next_gaussian(noise, j)
        measured_s[S_I2] += settings[SET_NOISE_CURRENTS] * next_gaussian(noise, j)
        changed = True
    if changed:
        task_derive(measured_s, p, measured_q)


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


@kernel("int64(float64[:, ::1], float64[:, ::1], float64[:, ::1], float64[:, ::1], "
        "float64[:, ::1], float64[:, ::1], int64, float64[:, ::1], uint64[::1], "
        "float32[:, ::1], float64[::1], float64[:, ::1], int64[::1], float64[:, ::1], "
        "int64[::1], boolean[::1], float64[::1], boolean)")
def step_batch(states, actions, params, settings, term_settings, geometry, n_sub, memory,
               noise, obs, reward, reward_terms, status, quantities, elapsed, active, work,
               observe_only):
    """One control step of every active robot. Returns 0, or 1 + the first active row
    whose action is not finite (and then changes nothing). Actions are clipped to
    [-1, 1] and scaled by v_max; a robot whose state stops being finite is held at its
    last finite state and gets status STATUS_NON_FINITE.

    With ``observe_only`` the active robots, just reset, are not stepped: their
    quantities and observations are computed from their state (the sensors read as at
    rest, the action zero), and ``actions``, ``reward``, ``reward_terms``, ``status`` and
    ``elapsed`` are neither read nor written. One entry point serves both, so a process
    compiles the sensing and observation once."""
    n = states.shape[0]
    stepped = not observe_only
    if stepped:
        for j in range(n):
            if active[j] and not (math.isfinite(actions[j, ACT_1])
                                  and math.isfinite(actions[j, ACT_2])):
                return 1 + j
    # Scratch vectors as views of ``work`` (allocated once by the batch, work_length()
    # long): allocating them per call costs more than a one-robot step.
    scratch = work[:6 * N_STATES].reshape((6, N_STATES))
    measured_s = work[6 * N_STATES:7 * N_STATES]
    measured_q = work[7 * N_STATES:7 * N_STATES + N_QUANTITIES]
    at = 7 * N_STATES + N_QUANTITIES
    volts, action, applied = work[at:at + 2], work[at + 2:at + 4], work[at + 4:at + 6]
    c = work[at + 6:at + 6 + N_CONSTANTS]
    for j in range(n):
        if not active[j]:
            continue
        s, m_j, settings_j, t_j = states[j], memory[j], settings[j], term_settings[j]
        finite = True
        if stepped:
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
            for m in range(N_STATES):
                finite = finite and math.isfinite(s[m])
            if not finite:
                for m in range(N_STATES):  # keep the last finite state
                    s[m] = scratch[5, m]
        else:
            action[ACT_1] = 0.0
            action[ACT_2] = 0.0
        measure(s, params[j], settings_j, geometry[j], m_j, quantities[j])
        if stepped:
            if finite:
                status[j] = status_robot(s, params[j], settings_j, quantities[j], m_j, action,
                                         t_j)
                reward[j] = reward_robot(s, params[j], settings_j, quantities[j], m_j, action,
                                         t_j, status[j], reward_terms[j])
            else:
                reward[j] = 0.0
                reward_terms[j, :] = 0.0
                status[j] = STATUS_NON_FINITE
        seen_s, seen_q = s, quantities[j]  # ideal sensors: the truth, no copy
        if settings_j[SET_NOISE_ON] > 0.0 or settings_j[SET_ENCODER_TICKS] > 0.0:
            sense(s, params[j], settings_j, quantities[j], m_j, noise, j, stepped, measured_s,
                  measured_q)
            seen_s, seen_q = measured_s, measured_q
        if stepped:
            task_remember(seen_s, params[j], settings_j, seen_q, m_j)
            m_j[MEM_PREVIOUS_ACTION_1] = action[ACT_1]
            m_j[MEM_PREVIOUS_ACTION_2] = action[ACT_2]
        observe_robot(seen_s, params[j], settings_j, seen_q, m_j, action, t_j, obs[j])
        if stepped:
            elapsed[j] += 1
    return 0


@kernel("void(float64[:, ::1], float64[::1], float64[::1], float64[::1], float64[::1], "
        "int64[::1], float64[:, ::1])")
def score_quantities(quantities, p, settings, term_settings, reward, status, reward_terms):
    """Status and reward of rows of quantities alone, for a task whose reward and
    termination terms read only its quantities (a goal task's ``compute_reward``): the
    same compiled terms as the step, with the robot's state, memory and action zero."""
    s = np.zeros(N_STATES)
    memory = np.zeros(N_MEMORY)
    action = np.zeros(2)
    for j in range(quantities.shape[0]):
        status[j] = status_robot(s, p, settings, quantities[j], memory, action, term_settings)
        reward[j] = reward_robot(s, p, settings, quantities[j], memory, action, term_settings,
                                 status[j], reward_terms[j])
