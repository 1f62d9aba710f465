"""``example.c``: the C model driven by the C controllers on the line task, in C alone.

The file reproduces one ``DiffDriveLine-v0`` episode of 20 s (400 steps) from the post's
case (K1 = 1, K2 = 0.99, start on the line at rest, heading along it) twice, once with
``diffdrive_ppo_step`` and once with the LQR, and prints the cross-track error every second.
Its line-task code is the env's step (``diffdrive_gym/engine/step.py``: action clip,
RK4 substeps from ``diffdrive_stable_substeps`` over the task's motor-constant corners,
tracking errors, the clipped cross-track integral, the observation), so the printed
trajectory is the Python episode's. Build: ``cc -std=c99 -O2 -Wall -Wextra -Werror
example.c -lm``.
"""

from __future__ import annotations

EXAMPLE_MOTOR_CONSTANTS = (1.0, 0.99)
"""(K1, K2) of the example episode: the post's 1 % weaker motor 2."""
EXAMPLE_STEPS = 400
"""Control steps of the example episode (20 s at 0.05 s; the env's time limit)."""
PRINT_EVERY = 20
"""Steps between printed rows (1 s)."""


def example_source(hub_force: str = "wheel") -> str:
    """The text of ``example.c`` (it includes the two generated headers)."""
    from diffdrive_gym.export.model_header import c_double

    k1, k2 = EXAMPLE_MOTOR_CONSTANTS
    return _EXAMPLE_TEMPLATE.format(hub_force=hub_force, k1=c_double(k1), k2=c_double(k2),
                                    steps=EXAMPLE_STEPS, every=PRINT_EVERY)


_EXAMPLE_TEMPLATE = r"""/* example.c -- the robot and its controllers in C alone (scripts/export.py)
 *
 * One 20 s episode of the diffdrive-gym line task (DiffDriveLine-v0, hub_force "{hub_force}")
 * from the post's case: motor constants K1 = {k1}, K2 = {k2}, start at rest on the line
 * heading along it. Driven once by the PPO policy and once by the LQR; prints the
 * cross-track error (m, left of the line > 0) every second. The env step below is the
 * env's own (diffdrive_gym/engine/step.py step_batch), so the numbers are the Python
 * episode's.
 *
 *   cc -std=c99 -O2 -Wall -Wextra -Werror example.c -lm -o example && ./example
 */
#include <stdio.h>

#include "diffdrive_model.h"
#include "diffdrive_controllers.h"

#define EXAMPLE_STEPS {steps}
#define EXAMPLE_PRINT_EVERY {every}

typedef struct {{
    double state[DIFFDRIVE_N_STATES];
    double params[DIFFDRIVE_N_PARAMS];
    double cross_track;          /* m */
    double heading_error;        /* rad */
    double speed;                /* m/s */
    double integral;             /* m s, of the cross-track error */
    double previous_action[2];
    float obs[DIFFDRIVE_N_OBS];
    int n_substeps;
}} line_env;

static double clip(double value, double bound)
{{
    double low = value > -bound ? value : -bound;
    return low < bound ? low : bound;
}}

static double wrap_angle(double angle)
{{
    return angle - 2.0 * DIFFDRIVE_PI * floor((angle + DIFFDRIVE_PI) / (2.0 * DIFFDRIVE_PI));
}}

/* Tracking errors of the wheel-base centre: cross-track (m), heading (rad), speed (m/s). */
static void line_errors(line_env *env)
{{
    const double *s = env->state, *p = env->params;
    const double dx = s[DIFFDRIVE_S_x] - DIFFDRIVE_LINE_X, dy = s[DIFFDRIVE_S_y] - DIFFDRIVE_LINE_Y;
    env->cross_track = -sin(DIFFDRIVE_LINE_HEADING) * dx + cos(DIFFDRIVE_LINE_HEADING) * dy;
    env->heading_error = wrap_angle(s[DIFFDRIVE_S_theta] - DIFFDRIVE_LINE_HEADING);
    env->speed = 0.5 * p[DIFFDRIVE_P_r] * (s[DIFFDRIVE_S_phi1_dot] + s[DIFFDRIVE_S_phi2_dot]);
}}

/* The observation from what the robot measures (here: from the simulated state). */
static void line_observe(line_env *env)
{{
    const double *s = env->state, *p = env->params;
    const double wheel_rates[2] = {{s[DIFFDRIVE_S_phi1_dot], s[DIFFDRIVE_S_phi2_dot]}};
    const double currents[2] = {{s[DIFFDRIVE_S_i1], s[DIFFDRIVE_S_i2]}};
    const double yaw_rate = p[DIFFDRIVE_P_r] / (2.0 * p[DIFFDRIVE_P_w])
                            * (s[DIFFDRIVE_S_phi1_dot] - s[DIFFDRIVE_S_phi2_dot]);
    diffdrive_line_observation(env->cross_track, env->heading_error, env->speed, yaw_rate,
                               wheel_rates, currents, env->previous_action, env->integral,
                               DIFFDRIVE_LINE_V_REF, p[DIFFDRIVE_P_r], env->obs);
}}

/* reset: the nominal robot with motor constants (k1, k2), at rest at the line's point. */
static int line_reset(line_env *env, double k1, double k2)
{{
    static const double nominal[DIFFDRIVE_N_PARAMS] = DIFFDRIVE_DEFAULT_PARAMS;
    double corners[4 * DIFFDRIVE_N_PARAMS];
    int i, j;
    for (j = 0; j < 4; ++j) {{      /* the motor-constant range's corners bound the poles */
        for (i = 0; i < DIFFDRIVE_N_PARAMS; ++i) corners[j * DIFFDRIVE_N_PARAMS + i] = nominal[i];
        double *row = corners + j * DIFFDRIVE_N_PARAMS;
        row[DIFFDRIVE_P_K1] = j < 2 ? DIFFDRIVE_LINE_K_LO : DIFFDRIVE_LINE_K_HI;
        row[DIFFDRIVE_P_K2] = j % 2 ? DIFFDRIVE_LINE_K_HI : DIFFDRIVE_LINE_K_LO;
    }}
    env->n_substeps = diffdrive_stable_substeps(corners, 4, DIFFDRIVE_LINE_CONTROL_DT,
                                                DIFFDRIVE_LINE_V_MAX);
    if (env->n_substeps < 1) return -1;
    for (i = 0; i < DIFFDRIVE_N_PARAMS; ++i) env->params[i] = nominal[i];
    env->params[DIFFDRIVE_P_K1] = k1;
    env->params[DIFFDRIVE_P_K2] = k2;
    for (i = 0; i < DIFFDRIVE_N_STATES; ++i) env->state[i] = 0.0;
    env->state[DIFFDRIVE_S_x] = DIFFDRIVE_LINE_X;
    env->state[DIFFDRIVE_S_y] = DIFFDRIVE_LINE_Y;
    env->state[DIFFDRIVE_S_theta] = DIFFDRIVE_LINE_HEADING;
    env->integral = 0.0;
    env->previous_action[0] = env->previous_action[1] = 0.0;
    line_errors(env);
    line_observe(env);
    return 0;
}}

/* One control step; returns 0 while running, 1 off the line, 2 heading, 3 non-finite. */
static int line_step(line_env *env, const float action[2])
{{
    double volts[2], saved[DIFFDRIVE_N_STATES];
    int i;
    env->previous_action[0] = clip((double)action[0], 1.0);
    env->previous_action[1] = clip((double)action[1], 1.0);
    volts[0] = env->previous_action[0] * DIFFDRIVE_LINE_V_MAX;
    volts[1] = env->previous_action[1] * DIFFDRIVE_LINE_V_MAX;
    for (i = 0; i < DIFFDRIVE_N_STATES; ++i) saved[i] = env->state[i];
    diffdrive_rk4(env->state, volts, env->params, DIFFDRIVE_LINE_CONTROL_DT / env->n_substeps,
                  env->n_substeps);
    for (i = 0; i < DIFFDRIVE_N_STATES; ++i) {{
        if (!isfinite(env->state[i])) {{
            for (i = 0; i < DIFFDRIVE_N_STATES; ++i) env->state[i] = saved[i];
            return 3;
        }}
    }}
    line_errors(env);
    env->integral = clip(env->integral + env->cross_track * DIFFDRIVE_LINE_CONTROL_DT,
                         DIFFDRIVE_LINE_INTEGRAL_LIMIT);
    line_observe(env);
    if (fabs(env->cross_track) > DIFFDRIVE_LINE_MAX_CROSS_TRACK) return 1;
    if (fabs(env->heading_error) > DIFFDRIVE_LINE_MAX_HEADING_ERROR) return 2;
    return 0;
}}

typedef void (*controller)(void *memory, const float obs[DIFFDRIVE_N_OBS], float action[2]);

static void ppo_controller(void *memory, const float obs[DIFFDRIVE_N_OBS], float action[2])
{{
    diffdrive_ppo_step((diffdrive_ppo_state *)memory, obs, action);
}}

static void lqr_controller(void *memory, const float obs[DIFFDRIVE_N_OBS], float action[2])
{{
    diffdrive_lqr_act((diffdrive_lqr_state *)memory, obs, action);
}}

/* Runs one episode; errors[k] is the cross-track error after k seconds (NAN once ended). */
static int run_episode(controller act, void *memory, double errors[])
{{
    line_env env;
    float action[2];
    int step, status = 0;
    if (line_reset(&env, {k1}, {k2}) != 0) return -1;
    errors[0] = env.cross_track;
    for (step = 1; step <= EXAMPLE_STEPS; ++step) {{
        if (status == 0) {{
            act(memory, env.obs, action);
            status = line_step(&env, action);
        }}
        if (step % EXAMPLE_PRINT_EVERY == 0)
            errors[step / EXAMPLE_PRINT_EVERY] = status == 0 ? env.cross_track : NAN;
    }}
    return env.n_substeps;
}}

int main(void)
{{
    enum {{ N_ROWS = EXAMPLE_STEPS / EXAMPLE_PRINT_EVERY + 1 }};
    double ppo[N_ROWS], lqr[N_ROWS];
    diffdrive_ppo_state ppo_memory;
    diffdrive_lqr_state lqr_memory;
    int k, n_substeps;
    diffdrive_ppo_reset(&ppo_memory);
    diffdrive_lqr_reset(&lqr_memory);
    n_substeps = run_episode(ppo_controller, &ppo_memory, ppo);
    if (n_substeps < 1 || run_episode(lqr_controller, &lqr_memory, lqr) < 1) {{
        fprintf(stderr, "no stable RK4 substep count for these parameters\n");
        return 1;
    }}
    printf("# diffdrive-gym line task in C: K1 = %g, K2 = %g, hub_force %s, "
           "%d RK4 substeps per %g s\n", {k1}, {k2}, DIFFDRIVE_HUB_FORCE, n_substeps,
           DIFFDRIVE_LINE_CONTROL_DT);
    printf("# t_s cross_track_error_m_ppo cross_track_error_m_lqr\n");
    for (k = 0; k < N_ROWS; ++k)
        printf("%4.1f % .12e % .12e\n", k * EXAMPLE_PRINT_EVERY * DIFFDRIVE_LINE_CONTROL_DT,
               ppo[k], lqr[k]);
    return 0;
}}
"""
