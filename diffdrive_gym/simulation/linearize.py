"""The minimal model linearised symbolically about straight driving along a line.

``linearize(params, hub_force, v_ref)`` returns the Jacobians A = df/dx (9, 9) and
B = df/dV (9, 2) of the minimal first-order model x' = f(x, V, p)
(:func:`diffdrive_gym.simulation.model.derive`) at the operating point of driving straight along
+x at ``v_ref``: theta = 0, phi1' = phi2' = v_ref / r, the steady currents (those that
keep the wheel rates constant: zero for this model, which has no friction) and the
steady voltages V_i = K_i phi_i' + R i_i. The differentiation is symbolic (sympy); the
result is evaluated with numpy for the given :class:`~diffdrive_gym.simulation.params.RobotParams`.

Why the minimal model and not the post's formulation: the post carries the rolling
constraints as Lagrange multipliers on the coordinates [x, y, theta, phi1, phi2]. Its
right-hand side is not an ODE in those coordinates (the multipliers are algebraic), so
its plain Jacobian is not a linearisation, as the post says; and sympy's
``LagrangesMethod.linearize`` (which exists today) gives wrong A, B for the post's
coordinate order with its nonholonomic constraints (project issue 4). The minimal model
has the constraints eliminated (the wheel rates are the independent speeds), so its
Jacobian is the true linearisation; ``tests/test_linearize.py`` checks it against
central finite differences of the compiled core.

The symbolic derivation costs a few seconds (sympy); each linear model is therefore
cached in memory and on disk beside the compiled kernels (:mod:`diffdrive_gym.cache`,
checksummed), keyed by a hash of the model's, the layout's and this module's source, the
sympy version and the operating point, so a warm process never imports sympy here.
"""

from __future__ import annotations

import dataclasses
import functools
import io
import math
from collections.abc import Callable
from pathlib import Path

import numpy as np

from diffdrive_gym import cache
from diffdrive_gym.simulation.layout import (
    N_INPUTS,
    N_PARAMETERS,
    N_STATES,
    PARAMETER_NAMES,
    STATE_NAMES,
    check_hub_force,
)
from diffdrive_gym.simulation.params import RobotParams
from diffdrive_gym.validation import finite_vector

_RATES = [STATE_NAMES.index("phi1_dot"), STATE_NAMES.index("phi2_dot")]
_CURRENTS = [STATE_NAMES.index("i1"), STATE_NAMES.index("i2")]
_K = [PARAMETER_NAMES.index("K1"), PARAMETER_NAMES.index("K2")]

JacobianFunction = Callable[[np.ndarray, np.ndarray, np.ndarray],
                            tuple[np.ndarray, np.ndarray, np.ndarray]]


@dataclasses.dataclass(frozen=True)
class LinearModel:
    """x' ~= f(x0, V0) + A (x - x0) + B (V - V0) about straight driving at ``v_ref``.

    Attributes:
        A: (9, 9) 1/s-type entries, d f_i / d x_k in ``layout.STATE_NAMES`` order.
        B: (9, 2) d f_i / d V_k (V1, V2).
        state: (9,) operating point x0 (x = y = phi_i = 0, theta = 0,
            phi_i' = v_ref / r rad/s, steady currents A).
        volts: (2,) V, steady voltages V0 at the operating point.
        params: the robot the model was linearised for.
        hub_force: the hub-force law of the model.
        v_ref: m/s, forward speed of the operating point.
    """

    A: np.ndarray
    B: np.ndarray
    state: np.ndarray
    volts: np.ndarray
    params: RobotParams
    hub_force: str
    v_ref: float


@functools.cache
def jacobian_function(hub_force: str = "wheel") -> JacobianFunction:
    """Compiled (lambdified) f, df/dx and df/dV of the minimal model (imports sympy).

    Returns g(state (9,), volts (2,), params (11,)) -> (f (9,), A (9, 9), B (9, 2)),
    float64 arrays.
    """
    import sympy as sp

    from diffdrive_gym.simulation.model import derive

    hub_force = check_hub_force(hub_force)
    model = derive(hub_force)
    jac_x = model.rhs.jacobian(model.states)
    jac_v = model.rhs.jacobian(model.inputs)
    function = sp.lambdify([model.states, model.inputs, model.parameters],
                           [model.rhs, jac_x, jac_v], "numpy", cse=True)

    def evaluate(state: np.ndarray, volts: np.ndarray, params: np.ndarray):
        f, a, b = function(state, volts, params)
        return (np.asarray(f, dtype=np.float64).reshape(N_STATES),
                np.asarray(a, dtype=np.float64).reshape(N_STATES, N_STATES),
                np.asarray(b, dtype=np.float64).reshape(N_STATES, N_INPUTS))

    return evaluate


def jacobians(
    state: np.ndarray,
    volts: np.ndarray,
    params: RobotParams | np.ndarray | None = None,
    hub_force: str = "wheel",
) -> tuple[np.ndarray, np.ndarray]:
    """Symbolic A = df/dx (9, 9) and B = df/dV (9, 2) at any state and voltages.

    state: (9,) in ``layout.STATE_NAMES`` order; volts: (2,) V; params: RobotParams or a
    (11,) array in ``layout.PARAMETER_NAMES`` order (default: the post's robot).
    """
    hub_force = check_hub_force(hub_force)
    state = finite_vector("state", state, N_STATES)
    volts = finite_vector("volts", volts, N_INPUTS)
    if params is None or isinstance(params, RobotParams):
        params = RobotParams.coerce(params).to_array()
    params = finite_vector("params", params, N_PARAMETERS)
    _, a, b = jacobian_function(hub_force)(state, volts, params)
    return a, b


def operating_point(
    params: RobotParams, hub_force: str = "wheel", v_ref: float = 2.0
) -> tuple[np.ndarray, np.ndarray]:
    """Straight driving along +x at ``v_ref`` m/s: the state x0 (9,) and voltages V0 (2,) V.

    The wheel accelerations are affine in the currents, so the steady currents solve one
    2 x 2 linear system; the steady voltages then zero the current rates. Imports sympy.
    """
    p = params.to_array()
    state = np.zeros(N_STATES)
    state[_RATES] = v_ref / params.r
    evaluate = jacobian_function(hub_force)
    f, a, _ = evaluate(state, np.zeros(N_INPUTS), p)
    # wheel accelerations f[rates] + A[rates, currents] di = 0 (exact: affine in i)
    state[_CURRENTS] = np.linalg.solve(a[np.ix_(_RATES, _CURRENTS)], -f[_RATES])
    volts = p[_K] * state[_RATES] + params.R * state[_CURRENTS]
    f, _, _ = evaluate(state, volts, p)
    scale = np.abs(volts).max() / params.L
    residual = np.abs(f[_RATES + _CURRENTS]).max()
    if not residual <= 1e-9 * scale:
        raise ValueError(f"no steady straight driving at v_ref={v_ref} for {params}")
    return state, volts


def _check_v_ref(v_ref: float) -> float:
    if isinstance(v_ref, bool) or not isinstance(v_ref, (int, float, np.floating, np.integer)) \
            or not math.isfinite(v_ref) or v_ref <= 0:
        raise ValueError(f"v_ref must be a finite number > 0 m/s, got {v_ref!r}")
    return float(v_ref)


def _cache_path(params: RobotParams, hub_force: str, v_ref: float) -> Path:
    here = Path(__file__)
    key = cache.content_key(
        [*cache.source_of(here, here.with_name("model.py"), here.with_name("layout.py")),
         hub_force, repr(v_ref), repr(params.to_array().tolist())],
        toolchain=("sympy",),
    )
    return cache.cache_dir() / f"linear_{hub_force}_{key}.npz"


def _load(path: Path) -> dict[str, np.ndarray] | None:
    """The cached arrays, or None if the file is missing or fails its checksum;
    CacheDirError if the cache directory is not private (see :mod:`diffdrive_gym.cache`)."""
    if path.parent.exists():
        cache.check_private_dir(path.parent)
    shapes = {"A": (N_STATES, N_STATES), "B": (N_STATES, N_INPUTS), "state": (N_STATES,),
              "volts": (N_INPUTS,)}
    payload = cache.read_checksummed(path)
    if payload is None:
        return None
    try:
        with np.load(io.BytesIO(payload)) as data:
            arrays = {name: np.array(data[name], dtype=np.float64) for name in shapes}
    except (OSError, KeyError, ValueError, EOFError):
        return None
    if any(arrays[name].shape != shape for name, shape in shapes.items()):
        return None
    return arrays


def _save(path: Path, arrays: dict[str, np.ndarray]) -> None:
    """Write the arrays to the cache; a failure (read-only disk) only costs the cache."""
    buffer = io.BytesIO()
    np.savez(buffer, **arrays)
    try:
        cache.private_cache_dir()
        cache.write_checksummed(path, buffer.getvalue())
    except OSError:
        pass


@functools.lru_cache(maxsize=64)
def _linearize_cached(params: RobotParams, hub_force: str, v_ref: float) -> LinearModel:
    path = _cache_path(params, hub_force, v_ref)
    arrays = _load(path)
    if arrays is None:
        state, volts = operating_point(params, hub_force, v_ref)
        a, b = jacobians(state, volts, params, hub_force)
        arrays = {"A": a, "B": b, "state": state, "volts": volts}
        _save(path, arrays)
    for array in arrays.values():
        array.setflags(write=False)
    return LinearModel(arrays["A"], arrays["B"], arrays["state"], arrays["volts"], params,
                       hub_force, v_ref)


def linearize(
    params: RobotParams | dict | None = None, hub_force: str = "wheel", v_ref: float = 2.0
) -> LinearModel:
    """A, B of the minimal model about straight driving along +x at ``v_ref`` m/s.

    params: RobotParams or a dict of its fields (default: the post's robot, K1 = K2 = 1);
    hub_force: "wheel" or "post"; v_ref: m/s, > 0. Cached in memory and on disk; the
    returned arrays are read-only.
    """
    return _linearize_cached(RobotParams.coerce(params), check_hub_force(hub_force),
                             _check_v_ref(v_ref))
