"""The controllers as a dependency-free C99 header, ``diffdrive_controllers.h``.

``controllers_header(policy, hub_force)`` returns the text of a header-only C99 file
(``<math.h>`` only) with

- the line task's observation encoding, ``diffdrive_line_observation``: the 12 float32
  components of ``DiffDriveLine-v0``'s observation from measurements in SI units, the
  same arithmetic as the env's compiled ``observe_robot`` (``diffdrive_gym/engine/step.py``, the
  terms of ``diffdrive_gym/tasks/tracking/terms.py``), its scales and bound written from
  ``diffdrive_gym/tasks/tracking/task.py``;
- the LQR agent (``agents.lqr.LQRAgent`` with its default settings for ``hub_force``):
  gains, operating point and anti-windup baked in as ``static const double``, its two
  integrators in a ``diffdrive_lqr_state`` struct;
- the PPO policy (:class:`agents.export.policy_weights.PolicyWeights`): VecNormalize's mean,
  scale and clip, the MLP's weights and the action clip baked in as ``static const``
  arrays, evaluated with plain loops and no allocation by ``diffdrive_ppo_act``; the
  policy's own last commands, if it was trained with a command history
  (:mod:`diffdrive_gym.integrations.command_history`), and the LQR it corrects, for a
  residual policy (:mod:`agents.residual`), in a ``diffdrive_ppo_state`` struct that
  ``diffdrive_ppo_step`` keeps: it appends the LQR's command and the history to the
  observation, runs the network and adds its scaled output to the LQR's command.

Every number is printed so that it round-trips exactly (17 significant digits for
doubles, the shortest round-tripping form for float32 weights).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from agents.export.policy_weights import Layer, PolicyWeights
from diffdrive_gym.engine.terms import OBSERVATION_BOUND
from diffdrive_gym.export.model_header import c_double
from diffdrive_gym.simulation.layout import STATE_NAMES, check_hub_force
from diffdrive_gym.tasks.line import task as line_task
from diffdrive_gym.tasks.tracking import task as tracking

EXPECTED_OBSERVATION = (
    "cross_track_error", "sin_heading_error", "cos_heading_error", "speed_error", "yaw_rate",
    "wheel_rate_1", "wheel_rate_2", "current_1", "current_2", "previous_action_1",
    "previous_action_2", "cross_track_integral",
)
"""The observation ``diffdrive_line_observation`` encodes; generation fails if the env's
``OBSERVATION_NAMES`` differ (so the C encoder cannot silently drift from the env)."""


def c_float(value: float) -> str:
    """The shortest C float literal that round-trips ``float32(value)``."""
    single = np.float32(value)
    if not np.isfinite(single):
        raise ValueError(f"cannot write {value!r} as a C float constant")
    text = str(single)
    return (text if any(ch in text for ch in ".e") else text + ".0") + "f"


def _array(values: np.ndarray, literal, per_line: int = 6, indent: int = 8) -> str:
    """Comma-separated C literals, ``per_line`` to a line."""
    items = [literal(v) for v in np.asarray(values).ravel()]
    lines = [", ".join(items[k:k + per_line]) for k in range(0, len(items), per_line)]
    return (",\n" + " " * indent).join(lines)


def _matrix(weight: np.ndarray, indent: int = 8) -> str:
    rows = ["{" + _array(row, c_float, per_line=8, indent=indent + 1) + "}" for row in weight]
    return (",\n" + " " * indent).join(rows)


def _activation_c(layer: Layer, variable: str) -> str:
    if layer.activation == "tanh":
        return f"tanhf({variable})"
    if layer.activation == "relu":
        return f"({variable} > 0.0f ? {variable} : 0.0f)"
    if layer.activation == "elu":
        return f"({variable} > 0.0f ? {variable} : {c_float(layer.alpha)} * expm1f({variable}))"
    if layer.activation == "leaky_relu":
        return f"({variable} >= 0.0f ? {variable} : {c_float(layer.alpha)} * {variable})"
    if layer.activation == "identity":
        return variable
    raise ValueError(f"unsupported activation {layer.activation!r}")


_PPO_STATE_TEMPLATE = """
/* The policy's memory (diffdrive_gym/integrations/command_history.py, agents/residual.py):
 * its input is the env's observation (DIFFDRIVE_PPO_N_ENV_OBS), then, for a policy that corrects
 * the LQR, the LQR's command (DIFFDRIVE_PPO_LQR_INPUTS = 2), then the
 * DIFFDRIVE_PPO_COMMAND_HISTORY outputs before the last one, newest first (the
 * observation's previous_action holds the last command). Run the robot with
 * diffdrive_ppo_reset at the start of each episode and diffdrive_ppo_step every step;
 * for a plain policy with no history diffdrive_ppo_step is diffdrive_ppo_act. */
#define DIFFDRIVE_PPO_COMMAND_HISTORY {history}
#define DIFFDRIVE_PPO_LQR_INPUTS {lqr_inputs}
#define DIFFDRIVE_PPO_N_ENV_OBS \\
    (DIFFDRIVE_PPO_N_OBS - DIFFDRIVE_PPO_LQR_INPUTS - 2 * DIFFDRIVE_PPO_COMMAND_HISTORY)
{residual_macro}
typedef struct {{
    float commands[DIFFDRIVE_PPO_COMMAND_HISTORY + 1][2];  /* network outputs, newest first */
{lqr_member}}} diffdrive_ppo_state;

DIFFDRIVE_API void diffdrive_ppo_reset(diffdrive_ppo_state *state);
DIFFDRIVE_API void diffdrive_ppo_step(diffdrive_ppo_state *state,
                                      const float obs[DIFFDRIVE_PPO_N_ENV_OBS],
                                      float action[2]);

/* Forget the previous episode. */
DIFFDRIVE_API void diffdrive_ppo_reset(diffdrive_ppo_state *state)
{{
    int k;
    for (k = 0; k <= DIFFDRIVE_PPO_COMMAND_HISTORY; ++k)
        state->commands[k][0] = state->commands[k][1] = 0.0f;
{lqr_reset}}}

/* action (2) in [-1, 1] for the env's observation obs and the memory in state; then
 * remembers what it needs. */
DIFFDRIVE_API void diffdrive_ppo_step(diffdrive_ppo_state *state,
                                      const float obs[DIFFDRIVE_PPO_N_ENV_OBS],
                                      float action[2])
{{
    const int older = DIFFDRIVE_PPO_N_ENV_OBS + DIFFDRIVE_PPO_LQR_INPUTS;
    float input[DIFFDRIVE_PPO_N_OBS], output[2];
    int i, k;
    for (i = 0; i < DIFFDRIVE_PPO_N_ENV_OBS; ++i) input[i] = obs[i];
{lqr_input}    for (k = 1; k <= DIFFDRIVE_PPO_COMMAND_HISTORY; ++k) {{
        input[older + 2 * (k - 1)] = state->commands[k][0];
        input[older + 2 * (k - 1) + 1] = state->commands[k][1];
    }}
    diffdrive_ppo_act(input, output);
    for (k = DIFFDRIVE_PPO_COMMAND_HISTORY; k > 0; --k) {{
        state->commands[k][0] = state->commands[k - 1][0];
        state->commands[k][1] = state->commands[k - 1][1];
    }}
    state->commands[0][0] = output[0];
    state->commands[0][1] = output[1];
{compose}}}"""

_PLAIN_OUTPUT = "    action[0] = output[0];\n    action[1] = output[1];\n"
_RESIDUAL_PARTS = {
    "residual_macro": ("/* action = clip(LQR + DIFFDRIVE_PPO_RESIDUAL_SCALE * output, -1, 1) */\n"
                       "#define DIFFDRIVE_PPO_RESIDUAL_SCALE {scale}\n"),
    "lqr_member": "    diffdrive_lqr_state lqr;  /* the LQR the policy corrects */\n",
    "lqr_reset": "    diffdrive_lqr_reset(&state->lqr);\n",
    "lqr_input": ("    diffdrive_lqr_act(&state->lqr, obs, &input[DIFFDRIVE_PPO_N_ENV_OBS]);\n"),
    "compose": ("    for (i = 0; i < 2; ++i) {{\n"
                "        const float a = input[DIFFDRIVE_PPO_N_ENV_OBS + i]\n"
                "                        + DIFFDRIVE_PPO_RESIDUAL_SCALE * output[i];\n"
                "        action[i] = a < -1.0f ? -1.0f : (a > 1.0f ? 1.0f : a);\n"
                "    }}\n"),
}


def _state_source(policy: PolicyWeights) -> str:
    """The ``diffdrive_ppo_state`` part: history, and the LQR for a residual policy."""
    if policy.residual_scale:
        parts = {key: text.format(scale=c_float(policy.residual_scale))
                 for key, text in _RESIDUAL_PARTS.items()}
    else:
        parts = {key: "" for key in _RESIDUAL_PARTS}
        parts["compose"] = _PLAIN_OUTPUT
    return _PPO_STATE_TEMPLATE.format(history=policy.command_history,
                                      lqr_inputs=policy.n_base, **parts)


def ppo_source(policy: PolicyWeights) -> str:
    """C99 of ``diffdrive_ppo_act`` (and its size macros) for one policy."""
    if policy.n_actions != 2:
        raise ValueError(f"the policy has {policy.n_actions} actions; the robot has 2 motors")
    layers = [*policy.hidden, policy.action]
    arch = " -> ".join([str(policy.n_obs)]
                       + [f"{layer.weight.shape[0]} {layer.activation}" for layer in layers])
    width = max(policy.n_obs, *(layer.weight.shape[0] for layer in layers))
    out = [f"/* PPO actor from {Path(policy.source).name}:\n"
           f" *   {arch}{' -> tanh' if policy.squash else ''} -> clip to [-1, 1].\n"
           " * Normalisation (VecNormalize): o = clip((obs - mean) * scale, -clip, clip) in\n"
           " * double, then float; layers in float, each output summed in input order\n"
           " * (b + w_0 x_0 + w_1 x_1 + ...) in DIFFDRIVE_PPO_ACCUMULATOR (float unless\n"
           " * defined before the include; the loops vectorise). */",
           f"#define DIFFDRIVE_PPO_N_OBS {policy.n_obs}",
           "#define DIFFDRIVE_PPO_N_ACTIONS 2",
           f"#define DIFFDRIVE_PPO_N_LAYERS {len(layers)}",
           "#define DIFFDRIVE_PPO_OBS_CLIP "
           + (c_double(policy.obs_clip) if policy.normalize else "INFINITY"),
           "#ifndef DIFFDRIVE_PPO_ACCUMULATOR",
           "#define DIFFDRIVE_PPO_ACCUMULATOR float",
           "#endif",
           "",
           "DIFFDRIVE_API void diffdrive_ppo_act(const float obs[DIFFDRIVE_PPO_N_OBS], "
           "float action[2]);",
           "",
           "/* action (2) in [-1, 1] for obs (DIFFDRIVE_PPO_N_OBS), deterministic. */",
           "DIFFDRIVE_API void diffdrive_ppo_act(const float obs[DIFFDRIVE_PPO_N_OBS], "
           "float action[2])",
           "{"]
    if policy.normalize:
        out += [f"    static const double obs_mean[{policy.n_obs}] = {{",
                "        " + _array(policy.obs_mean, c_double, per_line=4) + "};",
                f"    static const double obs_scale[{policy.n_obs}] = {{",
                "        " + _array(policy.obs_scale, c_double, per_line=4) + "};"]
    for k, layer in enumerate(layers):
        n_out, n_in = layer.weight.shape
        out += [f"    static const float w{k}[{n_in}][{n_out}] = {{  /* transposed: [in][out] */",
                "        " + _matrix(layer.weight.T) + "};",
                f"    static const float b{k}[{n_out}] = {{",
                "        " + _array(layer.bias, c_float, per_line=8) + "};"]
    out += [f"    float x[{width}];",
            f"    DIFFDRIVE_PPO_ACCUMULATOR y[{width}];",
            "    int i, j;",
            f"    for (i = 0; i < {policy.n_obs}; ++i) {{"]
    if policy.normalize:
        out += ["        double o = ((double)obs[i] - obs_mean[i]) * obs_scale[i];",
                "        if (o < -DIFFDRIVE_PPO_OBS_CLIP) o = -DIFFDRIVE_PPO_OBS_CLIP;",
                "        if (o > DIFFDRIVE_PPO_OBS_CLIP) o = DIFFDRIVE_PPO_OBS_CLIP;",
                "        x[i] = (float)o;"]
    else:
        out += ["        x[i] = obs[i];"]
    out += ["    }"]
    for k, layer in enumerate(layers):
        n_out, n_in = layer.weight.shape
        last = k == len(layers) - 1
        out += [f"    /* layer {k}: {n_in} -> {n_out}, {layer.activation} */",
                f"    for (i = 0; i < {n_out}; ++i) y[i] = b{k}[i];",
                f"    for (j = 0; j < {n_in}; ++j) {{",
                "        const DIFFDRIVE_PPO_ACCUMULATOR xj = x[j];",
                f"        for (i = 0; i < {n_out}; ++i) y[i] += w{k}[j][i] * xj;",
                "    }"]
        if not last:  # the action layer is linear: its clip follows
            out += [f"    for (i = 0; i < {n_out}; ++i) {{",
                    "        const float v = (float)y[i];",
                    f"        x[i] = {_activation_c(layer, 'v')};",
                    "    }"]
    out += ["    for (i = 0; i < 2; ++i) {",
            "        float a = " + ("tanhf((float)y[i]);" if policy.squash else "(float)y[i];"),
            "        action[i] = a < -1.0f ? -1.0f : (a > 1.0f ? 1.0f : a);",
            "    }",
            "}",
            _state_source(policy)]
    return "\n".join(out)


def _check_observation_layout() -> None:
    if tuple(line_task.OBSERVATION_NAMES) != EXPECTED_OBSERVATION:
        raise ValueError(
            "the env's observation changed (diffdrive_gym.tasks.line.task.OBSERVATION_NAMES = "
            f"{line_task.OBSERVATION_NAMES}); update the encoder in "
            "agents/export/controllers_header.py first")


def observation_source() -> str:
    """C99 of the line task's constants and ``diffdrive_line_observation``."""
    _check_observation_layout()
    task = line_task.LineTask()
    obs_macros = "\n".join(f"#define DIFFDRIVE_OBS_{name:<21} {k:2d}"
                           for k, name in enumerate(line_task.OBSERVATION_NAMES))
    lo, hi = task.motor_constant_range
    constants = {
        "LINE_CONTROL_DT": (task.control_dt, "s, control period"),
        "LINE_V_MAX": (task.v_max, "V at action +-1"),
        "LINE_V_REF": (task.v_ref, "m/s, target speed"),
        "LINE_X": (task.line_point[0], "m, a point of the line"),
        "LINE_Y": (task.line_point[1], "m"),
        "LINE_HEADING": (task.line_heading, "rad, direction of travel along the line"),
        "LINE_MAX_CROSS_TRACK": (task.max_cross_track, "m, episode ends beyond"),
        "LINE_MAX_HEADING_ERROR": (task.max_heading_error, "rad, episode ends beyond"),
        "LINE_K_LO": (lo, "N m/A, motor constants drawn in [K_LO, K_HI]"),
        "LINE_K_HI": (hi, "N m/A"),
        "LINE_INTEGRAL_LIMIT": (tracking.INTEGRAL_LIMIT, "m s, cross-track integral bound"),
        "OBS_BOUND": (OBSERVATION_BOUND, "every component clipped to +-bound"),
        "OBS_CROSS_TRACK_SCALE": (tracking.CROSS_TRACK_SCALE, "m"),
        "OBS_CURRENT_SCALE": (tracking.CURRENT_SCALE, "A"),
        "OBS_YAW_RATE_SCALE": (tracking.YAW_RATE_SCALE, "rad/s"),
        "OBS_INTEGRAL_SCALE": (tracking.INTEGRAL_SCALE, "m s"),
    }
    defines = "\n".join(f"#define DIFFDRIVE_{name:<22} {c_double(value):<20} /* {note} */"
                        for name, (value, note) in constants.items())
    return _OBSERVATION_TEMPLATE.format(n_obs=len(line_task.OBSERVATION_NAMES),
                                        obs_macros=obs_macros, defines=defines,
                                        pi=c_double(math.pi))


def lqr_source(hub_force: str = "wheel") -> str:
    """C99 of the LQR agent with its default settings for ``hub_force``."""
    from agents.lqr import LQRAgent

    agent = LQRAgent(hub_force=check_hub_force(hub_force))
    rates = [STATE_NAMES.index("phi1_dot"), STATE_NAMES.index("phi2_dot")]
    currents = [STATE_NAMES.index("i1"), STATE_NAMES.index("i2")]
    design, settings = agent.design, agent.settings
    gain = design.gain
    if gain.shape != (2, 8):
        raise ValueError(f"the LQR gain has shape {gain.shape}, expected (2, 8)")
    rows = ",\n        ".join("{" + _array(row, c_double, per_line=4, indent=9) + "}"
                              for row in gain)
    return _LQR_TEMPLATE.format(
        hub_force=hub_force,
        gain=rows,
        rate0=_array(design.state[rates], c_double),
        current0=_array(design.state[currents], c_double),
        volts0=_array(design.volts, c_double),
        v_ref=c_double(settings.v_ref),
        v_max=c_double(settings.v_max),
        dt=c_double(settings.control_dt),
        r=c_double(settings.params.r),
        band=c_double(agent.cross_track_integral.band),
        limit=c_double(agent.cross_track_integral.limit),
        speed_limit=c_double(agent.speed_integral.limit),
        poles=", ".join(f"{abs(p):.3f}" for p in sorted(design.closed_loop_poles, key=abs)),
    )


def controllers_header(policy: PolicyWeights, hub_force: str = "wheel") -> str:
    """The text of ``diffdrive_controllers.h``: observation encoder, LQR, PPO."""
    hub_force = check_hub_force(hub_force)
    return "\n\n".join([
        _HEADER_TOP.format(hub_force=hub_force, source=Path(policy.source).name),
        observation_source(),
        lqr_source(hub_force),
        ppo_source(policy),
        "#endif /* DIFFDRIVE_CONTROLLERS_H */\n",
    ])


_HEADER_TOP = """\
/* diffdrive_controllers.h -- controllers for the diffdrive-gym line task, as C99.
 *
 * Generated by agents.export.controllers_header (scripts/export.py); do not edit.
 * Header-only, needs <math.h> (-lm); no allocation. Contents:
 *   diffdrive_line_observation(...)   the observation of DiffDriveLine-v0 from measurements
 *   diffdrive_lqr_reset / _act        the LQR agent (hub_force = "{hub_force}" design)
 *   diffdrive_ppo_reset / _step       the PPO policy {source}, with its command history
 *   diffdrive_ppo_act(input, action)  its network alone (input: obs, then the history)
 * Actions are the two motor voltages as fractions of DIFFDRIVE_LINE_V_MAX, in [-1, 1].
 * Functions are static inline unless DIFFDRIVE_API is defined before the include.
 */
#ifndef DIFFDRIVE_CONTROLLERS_H
#define DIFFDRIVE_CONTROLLERS_H

#include <math.h>

#ifndef DIFFDRIVE_API
#define DIFFDRIVE_API static inline
#endif"""

_OBSERVATION_TEMPLATE = """\
/* ---------------------------------------------------------------- line task
 * The task's settings (LineTask defaults) and observation scales
 * (diffdrive_gym/tasks/tracking/task.py). */
#define DIFFDRIVE_PI 3.141592653589793
#define DIFFDRIVE_N_OBS {n_obs}
{obs_macros}
{defines}

DIFFDRIVE_API void diffdrive_line_observation(
    double cross_track_error, double heading_error, double speed, double yaw_rate,
    const double wheel_rates[2], const double currents[2], const double previous_action[2],
    double cross_track_integral, double v_ref, double r, float obs[DIFFDRIVE_N_OBS]);

static inline double diffdrive_clip_(double value, double bound)
{{
    double low = value > -bound ? value : -bound;   /* min(max(value, -bound), bound) */
    return low < bound ? low : bound;
}}

/* The observation (DIFFDRIVE_N_OBS float) of DiffDriveLine-v0 from measurements:
 *   cross_track_error m (left of the line > 0), heading_error rad (heading - line heading),
 *   speed m/s (forward speed of the wheel-base centre, r (phi1' + phi2') / 2), yaw_rate
 *   rad/s (r (phi1' - phi2') / (2 w)), wheel_rates rad/s, currents A, previous_action (the
 *   last applied action, clipped to [-1, 1]), cross_track_integral m s (the sum of
 *   e * control_dt after each step, clipped to +-DIFFDRIVE_LINE_INTEGRAL_LIMIT), v_ref m/s,
 *   r m (wheel radius). The env's own arithmetic (its observation terms), bit for bit. */
DIFFDRIVE_API void diffdrive_line_observation(
    double cross_track_error, double heading_error, double speed, double yaw_rate,
    const double wheel_rates[2], const double currents[2], const double previous_action[2],
    double cross_track_integral, double v_ref, double r, float obs[DIFFDRIVE_N_OBS])
{{
    const double bound = DIFFDRIVE_OBS_BOUND;
    const double wheel_rate_scale = v_ref / r;
    obs[DIFFDRIVE_OBS_cross_track_error] =
        (float)diffdrive_clip_(cross_track_error / DIFFDRIVE_OBS_CROSS_TRACK_SCALE, bound);
    obs[DIFFDRIVE_OBS_sin_heading_error] = (float)sin(heading_error);
    obs[DIFFDRIVE_OBS_cos_heading_error] = (float)cos(heading_error);
    obs[DIFFDRIVE_OBS_speed_error] = (float)diffdrive_clip_((speed - v_ref) / v_ref, bound);
    obs[DIFFDRIVE_OBS_yaw_rate] =
        (float)diffdrive_clip_(yaw_rate / DIFFDRIVE_OBS_YAW_RATE_SCALE, bound);
    obs[DIFFDRIVE_OBS_wheel_rate_1] =
        (float)diffdrive_clip_(wheel_rates[0] / wheel_rate_scale, bound);
    obs[DIFFDRIVE_OBS_wheel_rate_2] =
        (float)diffdrive_clip_(wheel_rates[1] / wheel_rate_scale, bound);
    obs[DIFFDRIVE_OBS_current_1] =
        (float)diffdrive_clip_(currents[0] / DIFFDRIVE_OBS_CURRENT_SCALE, bound);
    obs[DIFFDRIVE_OBS_current_2] =
        (float)diffdrive_clip_(currents[1] / DIFFDRIVE_OBS_CURRENT_SCALE, bound);
    obs[DIFFDRIVE_OBS_previous_action_1] = (float)previous_action[0];
    obs[DIFFDRIVE_OBS_previous_action_2] = (float)previous_action[1];
    obs[DIFFDRIVE_OBS_cross_track_integral] =
        (float)diffdrive_clip_(cross_track_integral / DIFFDRIVE_OBS_INTEGRAL_SCALE, bound);
}}"""

_LQR_TEMPLATE = """\
/* ---------------------------------------------------------------- LQR
 * agents.lqr.LQRAgent with its defaults (v_ref {v_ref} m/s, v_max {v_max} V, control_dt
 * {dt} s, the nominal robot K1 = K2 = 1, hub_force "{hub_force}"): discrete LQR with
 * integral action on the symbolic linearisation about straight driving.
 *   z = (e m, heading error rad, phi1' - phi0' rad/s, phi2' - phi0' rad/s, i1 - i0 A,
 *        i2 - i0 A, int e dt m s, int (v - v_ref) dt m)
 *   V = V0 - K z,  action = clip(V / v_max, -1, 1)
 * The integrals are updated after each step (not on the first call after reset), the
 * cross-track one only while |e| <= {band} m and clipped to +-{limit} m s, the speed one
 * clipped to +-{speed_limit} m. Closed-loop pole moduli: {poles}. */
typedef struct {{
    double cross_track_integral;  /* m s */
    double speed_integral;        /* m */
    int started;                  /* 0 until the first act after reset */
}} diffdrive_lqr_state;

DIFFDRIVE_API void diffdrive_lqr_reset(diffdrive_lqr_state *lqr);
DIFFDRIVE_API void diffdrive_lqr_act(diffdrive_lqr_state *lqr, const float obs[DIFFDRIVE_N_OBS],
                                     float action[2]);

/* Forget the previous episode (call at the start of each). */
DIFFDRIVE_API void diffdrive_lqr_reset(diffdrive_lqr_state *lqr)
{{
    lqr->cross_track_integral = 0.0;
    lqr->speed_integral = 0.0;
    lqr->started = 0;
}}

/* action (2) in [-1, 1] for the line task's observation obs (DIFFDRIVE_N_OBS). */
DIFFDRIVE_API void diffdrive_lqr_act(diffdrive_lqr_state *lqr, const float obs[DIFFDRIVE_N_OBS],
                                     float action[2])
{{
    static const double gain[2][8] = {{
        {gain}}};
    static const double rate0[2] = {{{rate0}}};        /* rad/s */
    static const double current0[2] = {{{current0}}};  /* A */
    static const double volts0[2] = {{{volts0}}};      /* V */
    const double v_ref = {v_ref}, v_max = {v_max}, dt = {dt}, r = {r};
    const double band = {band}, limit = {limit}, speed_limit = {speed_limit};
    const double rate_scale = v_ref / r;
    double z[8], e, speed;
    int i, j;
    e = (double)obs[DIFFDRIVE_OBS_cross_track_error] * DIFFDRIVE_OBS_CROSS_TRACK_SCALE;
    speed = (1.0 + (double)obs[DIFFDRIVE_OBS_speed_error]) * v_ref;
    z[0] = e;
    z[1] = atan2((double)obs[DIFFDRIVE_OBS_sin_heading_error],
                 (double)obs[DIFFDRIVE_OBS_cos_heading_error]);
    z[2] = (double)obs[DIFFDRIVE_OBS_wheel_rate_1] * rate_scale - rate0[0];
    z[3] = (double)obs[DIFFDRIVE_OBS_wheel_rate_2] * rate_scale - rate0[1];
    z[4] = (double)obs[DIFFDRIVE_OBS_current_1] * DIFFDRIVE_OBS_CURRENT_SCALE - current0[0];
    z[5] = (double)obs[DIFFDRIVE_OBS_current_2] * DIFFDRIVE_OBS_CURRENT_SCALE - current0[1];
    if (lqr->started) {{
        if (fabs(e) <= band) {{
            double value = lqr->cross_track_integral + e * dt;
            value = value > -limit ? value : -limit;
            lqr->cross_track_integral = value < limit ? value : limit;
        }}
        {{
            double value = lqr->speed_integral + (speed - v_ref) * dt;
            value = value > -speed_limit ? value : -speed_limit;
            lqr->speed_integral = value < speed_limit ? value : speed_limit;
        }}
    }}
    lqr->started = 1;
    z[6] = lqr->cross_track_integral;
    z[7] = lqr->speed_integral;
    for (i = 0; i < 2; ++i) {{
        double feedback = 0.0, a;
        for (j = 0; j < 8; ++j) feedback += gain[i][j] * z[j];
        a = (volts0[i] - feedback) / v_max;
        action[i] = (float)(a < -1.0 ? -1.0 : (a > 1.0 ? 1.0 : a));
    }}
}}"""
