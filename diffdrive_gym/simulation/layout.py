"""The order of the numbers in the state, input and parameter vectors, and their names.

The symbolic model, the generated kernels and every array in the package share this
layout, so it lives in one small module that imports nothing heavy (no sympy). Kernels
index arrays only through the named constants below (``S_*`` states, ``V_*`` inputs,
``P_*`` parameters); :mod:`diffdrive_gym.simulation.codegen` emits the same names, with the same
values, into the generated module, and its cache key covers this file.
"""

STATE_NAMES: tuple[str, ...] = (
    "x",  # m, wheel-base centre Cw along N.x
    "y",  # m, wheel-base centre Cw along N.y
    "theta",  # rad, heading of the body frame R about N.z
    "phi1",  # rad, wheel 1 (at -w R.y) angle about R.y
    "phi2",  # rad, wheel 2 (at +w R.y) angle about R.y
    "phi1_dot",  # rad/s
    "phi2_dot",  # rad/s
    "i1",  # A, motor 1 current
    "i2",  # A, motor 2 current
)
INPUT_NAMES: tuple[str, ...] = ("V1", "V2")  # V, motor terminal voltages
PARAMETER_NAMES: tuple[str, ...] = (
    "Izz", "t_w", "m_w", "r", "m_b", "w", "d", "R", "L", "K1", "K2",
)
HUB_FORCE_LAWS: tuple[str, ...] = ("wheel", "post")

N_STATES = len(STATE_NAMES)
N_INPUTS = len(INPUT_NAMES)
N_PARAMETERS = len(PARAMETER_NAMES)

S_X, S_Y, S_THETA, S_PHI1, S_PHI2, S_PHI1_DOT, S_PHI2_DOT, S_I1, S_I2 = range(N_STATES)
V_1, V_2 = range(N_INPUTS)
P_IZZ, P_T_W, P_M_W, P_R, P_M_B, P_W, P_D, P_R_COIL, P_L, P_K1, P_K2 = range(N_PARAMETERS)


def _prefixed(prefix: str, names: tuple[str, ...], overrides: dict[str, str]) -> dict[str, int]:
    return {prefix + overrides.get(name, name).upper(): k for k, name in enumerate(names)}


KERNEL_CONSTANTS: dict[str, int] = {
    "N_STATES": N_STATES,
    "N_INPUTS": N_INPUTS,
    "N_PARAMETERS": N_PARAMETERS,
    **_prefixed("S_", STATE_NAMES, {}),
    **_prefixed("V_", ("1", "2"), {}),
    # "R" (coil resistance) and "r" (wheel radius) differ only in case: P_R is the radius.
    **_prefixed("P_", PARAMETER_NAMES, {"R": "r_coil", "r": "r"}),
}
"""Every named index above, as the generated module defines it (codegen emits these)."""

assert all(globals()[name] == value for name, value in KERNEL_CONSTANTS.items()), \
    "the named indices disagree with STATE_NAMES / PARAMETER_NAMES"


DEPRECATED_HUB_FORCE_LAWS: dict[str, str] = {"seed": "post"}
"""Older spellings of a law -> its name: ``"seed"`` (the seed post's law) is ``"post"``."""


def check_hub_force(hub_force: str) -> str:
    """The law ``hub_force`` names: ``"wheel"`` (tau / r at the hubs) or ``"post"`` (the
    post's r * tau). The older spelling ``"seed"`` gives ``"post"`` with a
    DeprecationWarning; anything else raises ValueError."""
    if hub_force in DEPRECATED_HUB_FORCE_LAWS:
        import warnings

        name = DEPRECATED_HUB_FORCE_LAWS[hub_force]
        warnings.warn(f"hub_force={hub_force!r} is deprecated; use hub_force={name!r}",
                      DeprecationWarning, stacklevel=3)
        return name
    if hub_force not in HUB_FORCE_LAWS:
        raise ValueError(
            f"hub_force must be one of {HUB_FORCE_LAWS!r}, got {hub_force!r}"
        )
    return hub_force
