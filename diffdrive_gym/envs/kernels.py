"""The env's compiled step: physics, tracking errors, reward, termination, observation.

Plain Python compiled by :mod:`diffdrive_gym.codegen` together with the core's RK4 kernels,
so one call advances the whole batch. ``task`` is ``LineTask.to_array()``; its fields are
read by index in ``TASK_ARRAY_FIELDS`` order (task.py), e.g. task[0] = control_dt.

Per-robot arrays: states (n, 9) float64, actions (n, 2) float64, params (n, 11) float64,
memory (n, 3) float64 = (cross-track integral, previous action 1, previous action 2),
obs (n, 12) float32, reward (n,) float64, status (n,) int64 (0 running, 1 off the line,
2 heading error too large, 3 non-finite state), errors (n, 3) float64 = (cross-track
error m, heading error rad, forward speed m/s), elapsed (n,) int64 steps since reset.
"""

from __future__ import annotations

import math

import numpy as np

from diffdrive_gym.codegen import kernel


@kernel()
def wrap_angle(angle):
    """The angle in [-pi, pi)."""
    return angle - 2.0 * math.pi * math.floor((angle + math.pi) / (2.0 * math.pi))


@kernel()
def tracking_errors(s, p, task, errors):
    """Signed cross-track error (m, left of the line > 0), heading error (rad), speed (m/s)."""
    line_heading = task[5]
    dx = s[0] - task[3]
    dy = s[1] - task[4]
    errors[0] = -math.sin(line_heading) * dx + math.cos(line_heading) * dy
    errors[1] = wrap_angle(s[2] - line_heading)
    errors[2] = 0.5 * p[3] * (s[5] + s[6])


@kernel()
def clip(value, bound):
    return min(max(value, -bound), bound)


@kernel()
def observe(s, p, memory, task, errors, obs):
    """Fill one observation row (float32, each component clipped to +-task[13])."""
    v_ref = task[2]
    bound = task[13]
    wheel_rate_scale = v_ref / p[3]
    yaw_rate = p[3] / (2.0 * p[5]) * (s[5] - s[6])
    obs[0] = clip(errors[0] / task[9], bound)
    obs[1] = math.sin(errors[1])
    obs[2] = math.cos(errors[1])
    obs[3] = clip((errors[2] - v_ref) / v_ref, bound)
    obs[4] = clip(yaw_rate / task[11], bound)
    obs[5] = clip(s[5] / wheel_rate_scale, bound)
    obs[6] = clip(s[6] / wheel_rate_scale, bound)
    obs[7] = clip(s[7] / task[10], bound)
    obs[8] = clip(s[8] / task[10], bound)
    obs[9] = memory[1]
    obs[10] = memory[2]
    obs[11] = clip(memory[0] / task[12], bound)


@kernel()
def reward_of(errors, a1, a2, task):
    """r = r_speed * (w_t r_track + w_h r_heading) * (1 - w_e mean(a^2)), in [0, 1]."""
    v_ref = task[2]
    r_track = math.exp(-abs(errors[0]) / task[14])
    r_heading = 0.5 * (1.0 + math.cos(errors[1]))
    speed_error = (errors[2] - v_ref) / (task[15] * v_ref)
    r_speed = math.exp(-speed_error * speed_error)
    effort = 0.5 * (a1 * a1 + a2 * a2)
    return r_speed * (task[16] * r_track + task[17] * r_heading) * (1.0 - task[18] * effort)


@kernel()
def status_of(errors, task):
    if abs(errors[0]) > task[6]:
        return 1
    if abs(errors[1]) > task[7]:
        return 2
    return 0


@kernel("void(float64[:, ::1], float64[:, ::1], float64[:, ::1], float64[::1], "
        "float32[:, ::1], float64[:, ::1], int64[::1])")
def observe_rows(states, params, memory, task, obs, errors, rows):
    """Errors and observations of the robots in ``rows`` (after they were reset)."""
    for j in rows:
        tracking_errors(states[j], params[j], task, errors[j])
        observe(states[j], params[j], memory[j], task, errors[j], obs[j])


@kernel("int64(float64[:, ::1], float64[:, ::1], float64[:, ::1], float64[::1], int64, "
        "float64[:, ::1], float32[:, ::1], float64[::1], int64[::1], float64[:, ::1], "
        "int64[::1])")
def step_batch(states, actions, params, task, n_sub, memory, obs, reward, status, errors,
               elapsed):
    """One control step of every robot. Returns -1 (and changes nothing) if an action is
    not finite, else 0. Actions are clipped to [-1, 1] and scaled by v_max."""
    n = states.shape[0]
    n_states = N_STATES  # noqa: F821 - a compile-time constant of the generated module
    for j in range(n):
        if not (math.isfinite(actions[j, 0]) and math.isfinite(actions[j, 1])):
            return -1
    control_dt = task[0]
    v_max = task[1]
    h = control_dt / n_sub
    scratch = np.empty((6, n_states))
    volts = np.empty(2)
    c = np.empty(N_CONSTANTS)  # noqa: F821 - defined in the generated module
    for j in range(n):
        s = states[j]
        a1 = clip(actions[j, 0], 1.0)
        a2 = clip(actions[j, 1], 1.0)
        volts[0] = a1 * v_max
        volts[1] = a2 * v_max
        scratch[5] = s
        constants(params[j], c)  # noqa: F821
        for _ in range(n_sub):
            rk4_step(s, volts, c, h, scratch[0], scratch[1], scratch[2], scratch[3],  # noqa: F821
                     scratch[4])
        finite = True
        for m in range(n_states):
            finite = finite and math.isfinite(s[m])
        if not finite:
            s[:] = scratch[5]  # keep the last finite state
        tracking_errors(s, params[j], task, errors[j])
        limit = task[8]
        memory[j, 0] = clip(memory[j, 0] + errors[j, 0] * control_dt, limit)
        memory[j, 1] = a1
        memory[j, 2] = a2
        observe(s, params[j], memory[j], task, errors[j], obs[j])
        reward[j] = reward_of(errors[j], a1, a2, task) if finite else 0.0
        status[j] = status_of(errors[j], task) if finite else 3
        elapsed[j] += 1
    return 0


ENV_KERNELS = (wrap_angle, tracking_errors, clip, observe, reward_of, status_of,
               observe_rows, step_batch)
