"""The order of the numbers in the state, input and parameter vectors.

The symbolic model, the generated kernels and every array in the package share this
layout, so it lives in one small module that imports nothing heavy (no sympy).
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
HUB_FORCE_LAWS: tuple[str, ...] = ("wheel", "seed")

N_STATES = len(STATE_NAMES)
N_INPUTS = len(INPUT_NAMES)
N_PARAMETERS = len(PARAMETER_NAMES)


def check_hub_force(hub_force: str) -> str:
    """Return ``hub_force`` if it names a known law, else raise ValueError."""
    if hub_force not in HUB_FORCE_LAWS:
        raise ValueError(
            f"hub_force must be one of {HUB_FORCE_LAWS!r}, got {hub_force!r}"
        )
    return hub_force
