"""The symbolic model as a dependency-free C99 header, ``diffdrive_model.h``.

``model_header(hub_force)`` returns the text of a header-only C99 file (``<math.h>`` only)
generated from :func:`diffdrive_gym.simulation.model.derive` the way
:mod:`diffdrive_gym.simulation.codegen` generates the numba kernels: every parameter-only
subexpression is hoisted into
``diffdrive_constants`` (once per robot), the rest is common-subexpression eliminated
(``sympy.cse``) and printed with sympy's C99 code printer. It provides:

- ``diffdrive_rhs(state[9], volts[2], params[11], dstate[9])``: x' = f(x, V, p);
- ``diffdrive_rk4(state[9], volts[2], params[11], h, n_steps)``: n_steps classical RK4
  steps of h s, in place, the volts held (the same arithmetic as ``core.rk4_step``);
- ``diffdrive_stable_substeps(params, n_robots, control_dt, v_max)``: the substep count of
  ``core.stable_substeps`` (same probe states, same finite-difference Jacobian, same RK4
  stability test with margin 2), with a small Hessenberg-QR eigenvalue solver;
- index macros for states and parameters, and the post's default parameter values.

Units are SI throughout: m, rad, s, A, V, kg, ohm, H, N m/A. Functions are ``static
inline`` unless ``DIFFDRIVE_API`` is defined before the include (e.g. ``-DDIFFDRIVE_API=``
to give them external linkage in a shared library).
"""

from __future__ import annotations

import dataclasses

from diffdrive_gym.simulation.layout import (
    N_INPUTS,
    N_PARAMETERS,
    N_STATES,
    PARAMETER_NAMES,
    STATE_NAMES,
    check_hub_force,
)
from diffdrive_gym.simulation.params import RobotParams

DYNAMIC_STATES: tuple[str, ...] = ("phi1_dot", "phi2_dot", "i1", "i2")
"""The states whose rates depend on no position (x, y, theta, phi1, phi2): checked when
the header is generated. The Jacobian is then block triangular, its position block is
nilpotent (eigenvalues 0), and the fast poles are the eigenvalues of this 4 x 4 block."""

STATE_UNITS: dict[str, str] = {
    "x": "m", "y": "m", "theta": "rad", "phi1": "rad", "phi2": "rad",
    "phi1_dot": "rad/s", "phi2_dot": "rad/s", "i1": "A", "i2": "A",
}
PARAMETER_UNITS: dict[str, str] = {
    "Izz": "kg m^2", "t_w": "m", "m_w": "kg", "r": "m", "m_b": "kg", "w": "m", "d": "m",
    "R": "ohm", "L": "H", "K1": "N m/A", "K2": "N m/A",
}


def c_double(value: float) -> str:
    """A C double literal that round-trips ``value`` exactly (17 significant digits)."""
    text = repr(float(value))
    if text in ("inf", "-inf", "nan"):
        raise ValueError(f"cannot write {value!r} as a C constant")
    return text if any(ch in text for ch in ".e") else text + ".0"


def macro_name(name: str) -> str:
    """The index macro suffix of a state or parameter: its name as it is (r and R differ)."""
    return name


@dataclasses.dataclass(frozen=True)
class CModel:
    """The model's C code pieces (statements without indentation).

    Attributes:
        constants: statements of ``diffdrive_constants``.
        rhs: statements of ``diffdrive_rhs_c``.
        n_constants: length of the constants vector c.
    """

    constants: list[str]
    rhs: list[str]
    n_constants: int


def c_model(hub_force: str) -> CModel:
    """The model's C99 statements, printed from the shared pipeline
    (:func:`diffdrive_gym.simulation.model_source.model_code`)."""
    from sympy.printing.c import C99CodePrinter

    from diffdrive_gym.simulation.codegen import printed_model
    from diffdrive_gym.simulation.model import derive

    model = derive(check_hub_force(hub_force))
    positions = set(model.states[:5])
    for name in DYNAMIC_STATES:
        if model.rhs[STATE_NAMES.index(name)].free_symbols & positions:
            raise ValueError(f"d{name}/dt depends on a position: the substep rule assumes not")
    m = printed_model(hub_force, C99CodePrinter(), only_used=True)
    constants = [f"const double {name} = params[DIFFDRIVE_P_{macro_name(name)}];"
                 for name, _ in m.parameters]
    constants += [f"const double {symbol} = {text};" for symbol, text in m.constant_subs]
    constants += [f"c[{k}] = {text};  /* {what} */" for k, text, what in m.constants]
    rhs = [f"const double {name} = state[DIFFDRIVE_S_{macro_name(name)}];"
           for name, _ in m.states]
    rhs += [f"const double {name} = volts[{k}];" for name, k in m.inputs]
    rhs += [f"const double {symbol} = c[{k}];" for symbol, k in m.loaded]
    rhs += [f"const double {symbol} = {text};" for symbol, text in m.subs]
    rhs += [f"dstate[DIFFDRIVE_S_{macro_name(STATE_NAMES[k])}] = {text};"
            for k, text in m.derivatives]
    return CModel(constants, rhs, m.n_constants)


def _indent(lines: list[str], spaces: int = 4) -> str:
    return "\n".join(" " * spaces + line for line in lines)


def model_header(hub_force: str = "wheel") -> str:
    """The text of ``diffdrive_model.h`` for one hub-force law ("wheel" or "post")."""
    model = c_model(hub_force)
    defaults = RobotParams()
    state_macros = "\n".join(
        f"#define DIFFDRIVE_S_{macro_name(n):<9} {k}    /* {STATE_UNITS[n]} */"
        for k, n in enumerate(STATE_NAMES))
    param_macros = "\n".join(
        f"#define DIFFDRIVE_P_{macro_name(n):<4} {k:2d}  /* {PARAMETER_UNITS[n]} */"
        for k, n in enumerate(PARAMETER_NAMES))
    default_values = ", ".join(c_double(getattr(defaults, n)) for n in PARAMETER_NAMES)
    dynamic = ", ".join(f"DIFFDRIVE_S_{macro_name(n)}" for n in DYNAMIC_STATES)
    law = ("tau / r (the force a wheel torque exerts through the ground)" if hub_force == "wheel"
           else "r * tau (exactly as in the post; reproduces its figures)")
    return _MODEL_TEMPLATE.format(
        hub_force=hub_force,
        law=law,
        n_states=N_STATES,
        n_inputs=N_INPUTS,
        n_params=N_PARAMETERS,
        n_constants=model.n_constants,
        state_list=", ".join(STATE_NAMES),
        param_list=" ".join(PARAMETER_NAMES),
        state_macros=state_macros,
        param_macros=param_macros,
        default_values=default_values,
        constants_body=_indent(model.constants),
        rhs_body=_indent(model.rhs),
        n_dynamic=len(DYNAMIC_STATES),
        dynamic_states=dynamic,
    )


_MODEL_TEMPLATE = r"""/* diffdrive_model.h -- the differential-drive robot of diffdrive-gym, as C99.
 *
 * Generated by diffdrive_gym.export.model_header (scripts/export.py) from the
 * sympy.physics.mechanics derivation in diffdrive_gym/simulation/model.py; do not edit.
 * Header-only, needs <math.h> (-lm).
 *
 * Model: a two-wheeled robot rolling without slipping on the plane. Wheel-base centre Cw
 * at (x, y), heading theta about the vertical; wheel 1 a distance w to the right of Cw
 * (-w R.y), wheel 2 a distance w to its left (+w R.y), wheel angles phi1, phi2 (solid
 * cylinders of mass m_w, radius r, thickness t_w); a body of mass m_b and yaw inertia Izz
 * whose centre of mass is d ahead of the axle; a DC motor per wheel, L i' = V - K phi' - R i,
 * torque K i, applied at the hub as a force along the heading of magnitude
 *   {law}   (hub_force = "{hub_force}").
 * The rolling constraints are eliminated (the wheel rates are the independent speeds), so
 * the state is minimal:
 *
 *   state  (9):  {state_list}
 *                (m, m, rad, rad, rad, rad/s, rad/s, A, A)
 *   volts  (2):  V1, V2 motor terminal voltages (V)
 *   params (11): {param_list}  (RobotParams field order;
 *                kg m^2, m, kg, m, kg, m, m, ohm, H, N m/A, N m/A)
 *
 * Functions (static inline unless DIFFDRIVE_API is defined before the include):
 *   diffdrive_constants(params, c)       parameter-only subexpressions k0, k1, ... (once per robot)
 *   diffdrive_rhs_c(state, volts, c, ds) the state derivative from those constants
 *   diffdrive_rhs(state, volts, params, ds)        the same from the parameters
 *   diffdrive_rk4(state, volts, params, h, n)      n classical RK4 steps of h s, in place
 *   diffdrive_stable_substeps(params, n_robots, control_dt, v_max)
 *                                        RK4 substeps per control period (see below)
 * Temporaries: k<n> are parameter-only subexpressions, a<n> their common parts, e<n> the
 * common subexpressions of the state derivative (sympy.cse).
 */
#ifndef DIFFDRIVE_MODEL_H
#define DIFFDRIVE_MODEL_H

#include <math.h>

#ifndef DIFFDRIVE_API
#define DIFFDRIVE_API static inline
#endif

#define DIFFDRIVE_HUB_FORCE "{hub_force}"
#define DIFFDRIVE_N_STATES {n_states}    /* {state_list} */
#define DIFFDRIVE_N_INPUTS {n_inputs}    /* V1, V2 */
#define DIFFDRIVE_N_PARAMS {n_params}   /* RobotParams field order: {param_list} */
#define DIFFDRIVE_N_CONSTANTS {n_constants}

/* State indices (state[DIFFDRIVE_S_y] is y). */
{state_macros}

/* Parameter indices (params[DIFFDRIVE_P_K2] is K2; names as in RobotParams, r and R differ). */
{param_macros}

/* The post's robot (RobotParams() defaults), e.g.
 *   double params[DIFFDRIVE_N_PARAMS] = DIFFDRIVE_DEFAULT_PARAMS;
 *   params[DIFFDRIVE_P_K2] = 0.99; */
#define DIFFDRIVE_DEFAULT_PARAMS {{{default_values}}}

/* diffdrive_stable_substeps: the rule of diffdrive_gym.simulation.core.stable_substeps. */
#define DIFFDRIVE_STABILITY_MARGIN 2.0
#define DIFFDRIVE_MAX_SUBSTEP_SEARCH 10000

DIFFDRIVE_API void diffdrive_constants(const double params[DIFFDRIVE_N_PARAMS],
                                       double c[DIFFDRIVE_N_CONSTANTS]);
DIFFDRIVE_API void diffdrive_rhs_c(const double state[DIFFDRIVE_N_STATES],
                                   const double volts[DIFFDRIVE_N_INPUTS],
                                   const double c[DIFFDRIVE_N_CONSTANTS],
                                   double dstate[DIFFDRIVE_N_STATES]);
DIFFDRIVE_API void diffdrive_rhs(const double state[9], const double volts[2],
                                 const double params[11], double dstate[9]);
DIFFDRIVE_API void diffdrive_rk4(double state[9], const double volts[2],
                                 const double params[11], double h, int n_steps);
DIFFDRIVE_API int diffdrive_stable_substeps(const double *params, int n_robots,
                                            double control_dt, double v_max);

/* The parameter-only subexpressions of the model, c (DIFFDRIVE_N_CONSTANTS), from params (11). */
DIFFDRIVE_API void diffdrive_constants(const double params[DIFFDRIVE_N_PARAMS],
                                       double c[DIFFDRIVE_N_CONSTANTS])
{{
{constants_body}
}}

/* dstate = f(state, volts) for the robot whose diffdrive_constants are c. */
DIFFDRIVE_API void diffdrive_rhs_c(const double state[DIFFDRIVE_N_STATES],
                                   const double volts[DIFFDRIVE_N_INPUTS],
                                   const double c[DIFFDRIVE_N_CONSTANTS],
                                   double dstate[DIFFDRIVE_N_STATES])
{{
{rhs_body}
}}

/* dstate (9) = f(state (9), volts (2) V, params (11)): the model's right-hand side. */
DIFFDRIVE_API void diffdrive_rhs(const double state[9], const double volts[2],
                                 const double params[11], double dstate[9])
{{
    double c[DIFFDRIVE_N_CONSTANTS];
    diffdrive_constants(params, c);
    diffdrive_rhs_c(state, volts, c, dstate);
}}

/* n_steps classical RK4 steps of h seconds, state (9) updated in place, volts (2) held.
 * The same arithmetic, in the same order, as diffdrive_gym.simulation.core.rk4_step. */
DIFFDRIVE_API void diffdrive_rk4(double state[9], const double volts[2],
                                 const double params[11], double h, int n_steps)
{{
    double c[DIFFDRIVE_N_CONSTANTS];
    double k1[DIFFDRIVE_N_STATES], k2[DIFFDRIVE_N_STATES], k3[DIFFDRIVE_N_STATES];
    double k4[DIFFDRIVE_N_STATES], tmp[DIFFDRIVE_N_STATES];
    int step, m;
    diffdrive_constants(params, c);
    for (step = 0; step < n_steps; ++step) {{
        diffdrive_rhs_c(state, volts, c, k1);
        for (m = 0; m < DIFFDRIVE_N_STATES; ++m) tmp[m] = state[m] + 0.5 * h * k1[m];
        diffdrive_rhs_c(tmp, volts, c, k2);
        for (m = 0; m < DIFFDRIVE_N_STATES; ++m) tmp[m] = state[m] + 0.5 * h * k2[m];
        diffdrive_rhs_c(tmp, volts, c, k3);
        for (m = 0; m < DIFFDRIVE_N_STATES; ++m) tmp[m] = state[m] + h * k3[m];
        diffdrive_rhs_c(tmp, volts, c, k4);
        for (m = 0; m < DIFFDRIVE_N_STATES; ++m)
            state[m] += h / 6.0 * (k1[m] + 2.0 * k2[m] + 2.0 * k3[m] + k4[m]);
    }}
}}

/* ---------------------------------------------------------------- stable substeps
 *
 * diffdrive_stable_substeps(params, n_robots, control_dt, v_max) returns the fewest RK4
 * substeps n per control period control_dt (s) such that, for every robot (params: n_robots
 * rows of 11, row-major) and every eigenvalue lambda of the model's Jacobian at three probe
 * states, z = DIFFDRIVE_STABILITY_MARGIN * lambda * control_dt / n satisfies
 *   |1 + z + z^2/2 + z^3/6 + z^4/24| <= 1 + 1e-12   for decaying modes (Re lambda <= 0),
 *   |z| <= 1                                        for growing modes (Re lambda > 0).
 * Probe states (volts 0): at rest; both wheels at the top rate v_max / min(K1, K2) (the
 * minimum over all rows); spinning (+top, -top). The Jacobian is by central differences
 * with steps 1e-6 max(1, |s_k|). This is diffdrive_gym.simulation.core.stable_substeps
 * step by step, with one simplification that changes no eigenvalue: the rates of {dynamic_states}
 * depend on no position (checked when this file was generated), so the Jacobian is block
 * triangular, its position block is nilpotent (eigenvalues 0, never limiting) and only
 * the {n_dynamic} x {n_dynamic} block of these states is formed and solved (Hessenberg QR).
 * The search starts at ceil(control_dt max|lambda| margin / 2.83). Returns -1 if a
 * Jacobian is not finite or no n <= start + DIFFDRIVE_MAX_SUBSTEP_SEARCH is stable
 * (where the Python rule raises ValueError), or if n_robots is not in 1..64. The env
 * uses, for a motor-constant range (lo, hi), the four rows with (K1, K2) at its corners
 * and the other parameters nominal.
 */
#define DIFFDRIVE_N_DYNAMIC {n_dynamic}

/* Eigenvalues (wr + i wi) of the n x n matrix a (n <= DIFFDRIVE_N_DYNAMIC, 1-based rows and
 * columns 1..n; destroyed): Gaussian reduction to Hessenberg form, then the shifted QR
 * algorithm (Francis double shift). Returns 0, or -1 if it does not converge. */
static inline int diffdrive_eigenvalues_(double a[DIFFDRIVE_N_DYNAMIC + 1][DIFFDRIVE_N_DYNAMIC + 1],
                                         int n, double wr[], double wi[])
{{
    int nn, m, l, k, j, its, i, mmin;
    double z = 0.0, y, x, w, v, u, t, s, r = 0.0, q = 0.0, p = 0.0, anorm, swap;
    for (m = 2; m < n; m++) {{                 /* reduction to Hessenberg form */
        x = 0.0;
        i = m;
        for (j = m; j <= n; j++) {{
            if (fabs(a[j][m - 1]) > fabs(x)) {{
                x = a[j][m - 1];
                i = j;
            }}
        }}
        if (i != m) {{
            for (j = m - 1; j <= n; j++) {{ swap = a[i][j]; a[i][j] = a[m][j]; a[m][j] = swap; }}
            for (j = 1; j <= n; j++) {{ swap = a[j][i]; a[j][i] = a[j][m]; a[j][m] = swap; }}
        }}
        if (x != 0.0) {{
            for (i = m + 1; i <= n; i++) {{
                y = a[i][m - 1];
                if (y != 0.0) {{
                    y /= x;
                    a[i][m - 1] = y;
                    for (j = m; j <= n; j++) a[i][j] -= y * a[m][j];
                    for (j = 1; j <= n; j++) a[j][m] += y * a[j][i];
                }}
            }}
        }}
    }}
    for (i = 3; i <= n; i++)
        for (j = 1; j < i - 1; j++) a[i][j] = 0.0;
    anorm = 0.0;
    for (i = 1; i <= n; i++)
        for (j = (i > 1 ? i - 1 : 1); j <= n; j++) anorm += fabs(a[i][j]);
    nn = n;
    t = 0.0;
    while (nn >= 1) {{
        its = 0;
        do {{
            for (l = nn; l >= 2; l--) {{
                s = fabs(a[l - 1][l - 1]) + fabs(a[l][l]);
                if (s == 0.0) s = anorm;
                if (fabs(a[l][l - 1]) + s == s) {{
                    a[l][l - 1] = 0.0;
                    break;
                }}
            }}
            x = a[nn][nn];
            if (l == nn) {{                         /* one root found */
                wr[nn] = x + t;
                wi[nn--] = 0.0;
            }} else {{
                y = a[nn - 1][nn - 1];
                w = a[nn][nn - 1] * a[nn - 1][nn];
                if (l == nn - 1) {{                 /* two roots found */
                    p = 0.5 * (y - x);
                    q = p * p + w;
                    z = sqrt(fabs(q));
                    x += t;
                    if (q >= 0.0) {{
                        z = p + (p >= 0.0 ? fabs(z) : -fabs(z));
                        wr[nn - 1] = wr[nn] = x + z;
                        if (z != 0.0) wr[nn] = x - w / z;
                        wi[nn - 1] = wi[nn] = 0.0;
                    }} else {{
                        wr[nn - 1] = wr[nn] = x + p;
                        wi[nn - 1] = -(wi[nn] = z);
                    }}
                    nn -= 2;
                }} else {{
                    if (its == 60) return -1;
                    if (its == 10 || its == 20) {{  /* exceptional shift */
                        t += x;
                        for (i = 1; i <= nn; i++) a[i][i] -= x;
                        s = fabs(a[nn][nn - 1]) + fabs(a[nn - 1][nn - 2]);
                        y = x = 0.75 * s;
                        w = -0.4375 * s * s;
                    }}
                    ++its;
                    for (m = nn - 2; m >= l; m--) {{
                        z = a[m][m];
                        r = x - z;
                        s = y - z;
                        p = (r * s - w) / a[m + 1][m] + a[m][m + 1];
                        q = a[m + 1][m + 1] - z - r - s;
                        r = a[m + 2][m + 1];
                        s = fabs(p) + fabs(q) + fabs(r);
                        p /= s;
                        q /= s;
                        r /= s;
                        if (m == l) break;
                        u = fabs(a[m][m - 1]) * (fabs(q) + fabs(r));
                        v = fabs(p) * (fabs(a[m - 1][m - 1]) + fabs(z) + fabs(a[m + 1][m + 1]));
                        if (u + v == v) break;
                    }}
                    for (i = m + 2; i <= nn; i++) {{
                        a[i][i - 2] = 0.0;
                        if (i != m + 2) a[i][i - 3] = 0.0;
                    }}
                    for (k = m; k <= nn - 1; k++) {{
                        if (k != m) {{
                            p = a[k][k - 1];
                            q = a[k + 1][k - 1];
                            r = 0.0;
                            if (k != nn - 1) r = a[k + 2][k - 1];
                            x = fabs(p) + fabs(q) + fabs(r);
                            if (x != 0.0) {{
                                p /= x;
                                q /= x;
                                r /= x;
                            }}
                        }}
                        s = sqrt(p * p + q * q + r * r);
                        if (p < 0.0) s = -s;
                        if (s != 0.0) {{
                            if (k == m) {{
                                if (l != m) a[k][k - 1] = -a[k][k - 1];
                            }} else {{
                                a[k][k - 1] = -s * x;
                            }}
                            p += s;
                            x = p / s;
                            y = q / s;
                            z = r / s;
                            q /= p;
                            r /= p;
                            for (j = k; j <= nn; j++) {{
                                p = a[k][j] + q * a[k + 1][j];
                                if (k != nn - 1) {{
                                    p += r * a[k + 2][j];
                                    a[k + 2][j] -= p * z;
                                }}
                                a[k + 1][j] -= p * y;
                                a[k][j] -= p * x;
                            }}
                            mmin = nn < k + 3 ? nn : k + 3;
                            for (i = l; i <= mmin; i++) {{
                                p = x * a[i][k] + y * a[i][k + 1];
                                if (k != nn - 1) {{
                                    p += z * a[i][k + 2];
                                    a[i][k + 2] -= p * r;
                                }}
                                a[i][k + 1] -= p * q;
                                a[i][k] -= p;
                            }}
                        }}
                    }}
                }}
            }}
        }} while (l < nn - 1);
    }}
    return 0;
}}

/* |R(z)| of classical RK4 at z = re + i im, R(z) = 1 + z + z^2/2 + z^3/6 + z^4/24. */
static inline double diffdrive_rk4_amplification_(double re, double im)
{{
    double re2 = re * re - im * im, im2 = 2.0 * re * im;
    double re3 = re2 * re - im2 * im, im3 = re2 * im + im2 * re;
    double re4 = re3 * re - im3 * im, im4 = re3 * im + im3 * re;
    double sum_re = 1.0 + re + re2 / 2.0 + re3 / 6.0 + re4 / 24.0;
    double sum_im = im + im2 / 2.0 + im3 / 6.0 + im4 / 24.0;
    return sqrt(sum_re * sum_re + sum_im * sum_im);
}}

DIFFDRIVE_API int diffdrive_stable_substeps(const double *params, int n_robots,
                                            double control_dt, double v_max)
{{
    static const int dynamic[DIFFDRIVE_N_DYNAMIC] = {{{dynamic_states}}};
    enum {{ N_PROBES = 3, N_EIG = DIFFDRIVE_N_DYNAMIC }};
    double k_min = INFINITY, top_rate, largest = 0.0, eig_re[64 * N_PROBES * N_EIG];
    double eig_im[64 * N_PROBES * N_EIG];
    int n_eig = 0, row, probe, i, k, n, attempt;
    if (n_robots < 1 || n_robots > 64 || !(control_dt > 0.0) || !(v_max > 0.0)) return -1;
    for (row = 0; row < n_robots; ++row) {{
        const double *p = params + DIFFDRIVE_N_PARAMS * row;
        if (p[DIFFDRIVE_P_K1] < k_min) k_min = p[DIFFDRIVE_P_K1];
        if (p[DIFFDRIVE_P_K2] < k_min) k_min = p[DIFFDRIVE_P_K2];
    }}
    top_rate = v_max / k_min;
    for (row = 0; row < n_robots; ++row) {{
        const double *p = params + DIFFDRIVE_N_PARAMS * row;
        double c[DIFFDRIVE_N_CONSTANTS];
        diffdrive_constants(p, c);
        for (probe = 0; probe < N_PROBES; ++probe) {{
            static const double zero_volts[DIFFDRIVE_N_INPUTS] = {{0.0, 0.0}};
            double s[DIFFDRIVE_N_STATES] = {{0.0}}, forward[DIFFDRIVE_N_STATES];
            double backward[DIFFDRIVE_N_STATES], a[N_EIG + 1][N_EIG + 1], wr[N_EIG + 1];
            double wi[N_EIG + 1];
            if (probe > 0) {{
                s[DIFFDRIVE_S_phi1_dot] = top_rate;
                s[DIFFDRIVE_S_phi2_dot] = probe == 1 ? top_rate : -top_rate;
            }}
            for (k = 0; k < N_EIG; ++k) {{
                const int col = dynamic[k];
                const double centre = s[col];
                const double step = 1e-6 * (fabs(centre) > 1.0 ? fabs(centre) : 1.0);
                s[col] = centre + step;
                diffdrive_rhs_c(s, zero_volts, c, forward);
                s[col] = centre - step;
                diffdrive_rhs_c(s, zero_volts, c, backward);
                s[col] = centre;
                for (i = 0; i < N_EIG; ++i) {{
                    a[i + 1][k + 1] = (forward[dynamic[i]] - backward[dynamic[i]]) / (2.0 * step);
                    if (!isfinite(a[i + 1][k + 1])) return -1;
                }}
            }}
            if (diffdrive_eigenvalues_(a, N_EIG, wr, wi) != 0) return -1;
            for (i = 1; i <= N_EIG; ++i) {{
                const double magnitude = sqrt(wr[i] * wr[i] + wi[i] * wi[i]);
                if (!isfinite(magnitude)) return -1;
                if (magnitude > largest) largest = magnitude;
                eig_re[n_eig] = wr[i];
                eig_im[n_eig++] = wi[i];
            }}
        }}
    }}
    n = (int)ceil(control_dt * largest * DIFFDRIVE_STABILITY_MARGIN / 2.83);
    if (n < 1) n = 1;
    for (attempt = 0; attempt < DIFFDRIVE_MAX_SUBSTEP_SEARCH; ++attempt, ++n) {{
        const double scale = DIFFDRIVE_STABILITY_MARGIN * control_dt / n;
        int stable = 1;
        for (i = 0; i < n_eig && stable; ++i) {{
            const double re = scale * eig_re[i], im = scale * eig_im[i];
            if (eig_re[i] <= 0.0)
                stable = diffdrive_rk4_amplification_(re, im) <= 1.0 + 1e-12;
            else
                stable = sqrt(re * re + im * im) <= 1.0;
        }}
        if (stable) return n;
    }}
    return -1;
}}

#endif /* DIFFDRIVE_MODEL_H */
"""
