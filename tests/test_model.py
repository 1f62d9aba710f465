"""The compiled model equals a literal port of the post's LagrangesMethod derivation.

The port (``tests/post_reference.py``) carries the rolling constraints as Lagrange
multipliers and solves for (q'', lambda) numerically; the package eliminates them by
projection and compiles the result. Agreement at random states, inputs and parameters
(d != 0 included) checks the elimination, the code generation and the compilation.
"""

from __future__ import annotations

import numpy as np
import post_reference
import pytest

from diffdrive_gym import RobotParams
from diffdrive_gym.simulation import codegen, core, model
from diffdrive_gym.simulation.layout import HUB_FORCE_LAWS, PARAMETER_NAMES

N_SAMPLES = 150
RELATIVE_TOLERANCE = 1e-9


def random_batch(seed: int, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """n random (states (n, 9), volts (n, 2), params (n, 11)), C-contiguous float64.

    Parameters are the post's values times log-uniform factors in [1/2, 2]; d is
    uniform in [-0.5, 0.5] m (0 for the first sample, the post's case); wheel rates up
    to 60 rad/s, currents up to 500 A, voltages up to 24 V.
    """
    rng = np.random.default_rng(seed)
    params = RobotParams().to_array() * np.exp(rng.uniform(-np.log(2), np.log(2), (n, 11)))
    params[:, PARAMETER_NAMES.index("d")] = rng.uniform(-0.5, 0.5, n)
    params[0, PARAMETER_NAMES.index("d")] = 0.0
    states = np.column_stack([
        rng.uniform(-10.0, 10.0, (n, 2)),  # x, y
        rng.uniform(-np.pi, np.pi, n),  # theta
        rng.uniform(-50.0, 50.0, (n, 2)),  # phi1, phi2
        rng.uniform(-60.0, 60.0, (n, 2)),  # wheel rates
        rng.uniform(-500.0, 500.0, (n, 2)),  # currents
    ])
    volts = rng.uniform(-24.0, 24.0, (n, 2))
    return (np.ascontiguousarray(states), np.ascontiguousarray(volts),
            np.ascontiguousarray(params))


def kernel_rhs(hub_force: str, states, volts, params) -> np.ndarray:
    """core.batch_kernels(hub_force).rhs_batch as a function, (n, 9)."""
    out = np.empty_like(states)
    core.batch_kernels(hub_force).rhs_batch(states, volts, params, out)
    return out


def relative_error(actual: np.ndarray, expected: np.ndarray) -> np.ndarray:
    """|a - b| / max(|b|, scale), scale = 1e-3 * the column's largest |b|.

    The floor keeps a component that happens to cancel to nearly zero at one sample
    (e.g. a wheel acceleration between its motor and velocity terms) from demanding
    agreement far below the rounding error of its terms.
    """
    scale = 1e-3 * np.max(np.abs(expected), axis=0, keepdims=True)
    return np.abs(actual - expected) / np.maximum(np.abs(expected), scale)


@pytest.mark.parametrize("hub_force", HUB_FORCE_LAWS)
def test_kernel_equals_post_lagranges_method(hub_force: str) -> None:
    """All 9 derivatives, wheel accelerations included, match the post's derivation."""
    states, volts, params = random_batch(seed=2 + HUB_FORCE_LAWS.index(hub_force), n=N_SAMPLES)
    assert np.sum(np.abs(params[:, PARAMETER_NAMES.index("d")]) > 0.1) > N_SAMPLES // 2
    expected = np.array([
        post_reference.state_derivative(s, v, p, hub_force)
        for s, v, p in zip(states, volts, params, strict=True)
    ])
    actual = kernel_rhs(hub_force, states, volts, params)
    assert np.all(np.isfinite(actual))
    error = relative_error(actual, expected)
    assert error.max() <= RELATIVE_TOLERANCE, (
        f"worst relative error {error.max():.3g} at (sample, component) "
        f"{np.unravel_index(error.argmax(), error.shape)}"
    )
    # The accelerations are not trivially equal: they depend on d and the law.
    assert np.ptp(expected[:, 5:7]) > 1.0


def test_hub_force_laws_differ_by_their_force() -> None:
    """Same state, two laws: the wheel accelerations differ, kinematics and circuits do not."""
    states, volts, params = random_batch(seed=7, n=10)
    seed_rhs = kernel_rhs("post", states, volts, params)
    wheel_rhs = kernel_rhs("wheel", states, volts, params)
    np.testing.assert_array_equal(seed_rhs[:, :5], wheel_rhs[:, :5])
    np.testing.assert_allclose(seed_rhs[:, 7:], wheel_rhs[:, 7:], rtol=1e-14)
    assert np.all(np.abs(seed_rhs[:, 5:7] - wheel_rhs[:, 5:7]) > 1e-6)


@pytest.mark.parametrize("hub_force", HUB_FORCE_LAWS)
def test_numpy_reference_agrees_with_compiled_kernel(hub_force: str) -> None:
    """codegen.numpy_rhs (lambdify of model.rhs) equals the numba kernel to rounding."""
    states, volts, params = random_batch(seed=11, n=N_SAMPLES)
    reference = codegen.numpy_rhs(hub_force)(states, volts, params)
    assert reference.shape == (N_SAMPLES, 9)
    error = relative_error(kernel_rhs(hub_force, states, volts, params), reference)
    assert error.max() <= 1e-12


def test_derive_rejects_unknown_hub_force() -> None:
    with pytest.raises(ValueError, match="hub_force") as info:
        model.derive("ground")
    message = str(info.value)
    assert all(law in message for law in HUB_FORCE_LAWS)
    assert "ground" in message


def test_derived_model_layout() -> None:
    """9 states, 2 inputs, 11 parameters, in layout order; the reduced mass matrix is SPD."""
    derived = model.derive("wheel")
    assert [s.name for s in derived.states] == list(model.STATE_NAMES)
    assert [s.name for s in derived.parameters] == list(PARAMETER_NAMES)
    assert derived.rhs.shape == (9, 1)
    import sympy as sp

    mass = sp.lambdify(derived.parameters, derived.mass_matrix, "numpy")(
        *RobotParams(d=0.3).to_array()
    )
    mass = np.array(mass, dtype=np.float64)
    np.testing.assert_allclose(mass, mass.T, rtol=1e-14)
    assert np.all(np.linalg.eigvalsh(mass) > 0)
