"""The symbolic linearisation equals finite differences of the compiled core.

A = df/dx is compared with ``core.kernels(hub_force).rhs_jacobian`` (central differences
inside the compiled kernel), B = df/dV with central differences of ``rhs_batch`` in the
voltages, at the straight-driving operating point and at a random state with random
parameters (d != 0, mismatched motors), for both hub-force laws.
"""

from __future__ import annotations

import numpy as np
import pytest

from diffdrive_gym import RobotParams
from diffdrive_gym.simulation import core
from diffdrive_gym.simulation.layout import HUB_FORCE_LAWS, STATE_NAMES
from diffdrive_gym.simulation.linearize import _load, jacobians, linearize, operating_point

RELATIVE_TOLERANCE = 1e-6
VOLT_STEP = 1e-4  # V, central-difference step for B


def random_point(seed: int) -> tuple[np.ndarray, np.ndarray, RobotParams]:
    """A state far from straight driving, voltages, and a non-nominal robot (d = 0.1 m)."""
    rng = np.random.default_rng(seed)
    state = np.concatenate([
        rng.uniform(-2.0, 2.0, 2),  # x, y m
        rng.uniform(-np.pi, np.pi, 1),  # theta rad
        rng.uniform(-5.0, 5.0, 2),  # phi1, phi2 rad
        rng.uniform(-20.0, 20.0, 2),  # wheel rates rad/s
        rng.uniform(-100.0, 100.0, 2),  # currents A
    ])
    volts = rng.uniform(-24.0, 24.0, 2)
    return state, volts, RobotParams(d=0.1, K1=0.97, K2=1.04, Izz=4.0)


def finite_difference_jacobians(hub_force: str, state, volts, params: RobotParams):
    """(A (9, 9), B (9, 2)) of the compiled core by central differences."""
    kernels = core.kernels(hub_force)
    p = params.to_array()
    a = np.empty((9, 9))
    kernels.rhs_jacobian(np.array(state, dtype=np.float64), np.array(volts, dtype=np.float64),
                         p, a)
    volts_pm = np.tile(np.asarray(volts, dtype=np.float64), (4, 1))
    for j in range(2):
        volts_pm[2 * j, j] += VOLT_STEP
        volts_pm[2 * j + 1, j] -= VOLT_STEP
    out = np.empty((4, 9))
    core.batch_kernels(hub_force).rhs_batch(np.tile(state, (4, 1)), volts_pm, np.tile(p, (4, 1)),
                                            out)
    b = np.column_stack([(out[2 * j] - out[2 * j + 1]) / (2 * VOLT_STEP) for j in range(2)])
    return a, b


def assert_close(symbolic: np.ndarray, numeric: np.ndarray) -> None:
    """Entry-wise relative agreement; entries that are zero need |.| <= 1e-6 * max |A|."""
    scale = np.abs(symbolic).max()
    np.testing.assert_allclose(symbolic, numeric, rtol=RELATIVE_TOLERANCE,
                               atol=RELATIVE_TOLERANCE * 1e-3 * scale)


@pytest.mark.parametrize("hub_force", HUB_FORCE_LAWS)
@pytest.mark.parametrize("params", [RobotParams(), RobotParams(d=0.1, K2=0.99)],
                         ids=["post", "d=0.1"])
def test_jacobians_at_the_operating_point(hub_force: str, params: RobotParams) -> None:
    model = linearize(params, hub_force, v_ref=2.0)
    a_fd, b_fd = finite_difference_jacobians(hub_force, model.state, model.volts, params)
    assert_close(model.A, a_fd)
    assert_close(model.B, b_fd)


@pytest.mark.parametrize("hub_force", HUB_FORCE_LAWS)
def test_jacobians_at_a_random_state(hub_force: str) -> None:
    state, volts, params = random_point(seed=7)
    a, b = jacobians(state, volts, params, hub_force)
    a_fd, b_fd = finite_difference_jacobians(hub_force, state, volts, params)
    assert_close(a, a_fd)
    assert_close(b, b_fd)
    # d != 0: the wheel accelerations depend on the wheel rates (velocity terms)
    assert np.all(np.abs(a[5:7, 5:7]) > 1e-3)


@pytest.mark.parametrize("hub_force", HUB_FORCE_LAWS)
def test_operating_point_is_steady_straight_driving(hub_force: str) -> None:
    params = RobotParams(d=0.1)
    state, volts = operating_point(params, hub_force, v_ref=1.5)
    out = np.empty((1, 9))
    core.batch_kernels(hub_force).rhs_batch(state[None], volts[None], params.to_array()[None], out)
    derivative = dict(zip(STATE_NAMES, out[0], strict=True))
    assert derivative["x"] == pytest.approx(1.5)
    for name in ("y", "theta", "phi1_dot", "phi2_dot", "i1", "i2"):
        assert abs(derivative[name]) < 1e-9 * volts.max() / params.L, name
    np.testing.assert_allclose(state[5:7], 1.5 / params.r)
    np.testing.assert_allclose(volts, 1.5 / params.r * np.array([params.K1, params.K2]))


def test_linear_model_has_the_kinematics() -> None:
    """y' = v_ref theta, theta' = r (phi1' - phi2') / 2w: the couplings an LQR relies on."""
    p = RobotParams()
    model = linearize(p, "wheel", v_ref=2.0)
    y, theta, rate1, rate2 = (STATE_NAMES.index(n) for n in ("y", "theta", "phi1_dot",
                                                             "phi2_dot"))
    assert model.A[y, theta] == pytest.approx(2.0)
    assert model.A[theta, rate1] == pytest.approx(p.r / (2 * p.w))
    assert model.A[theta, rate2] == pytest.approx(-p.r / (2 * p.w))
    np.testing.assert_allclose(model.B[7:], np.eye(2) / p.L)


def test_linearize_is_cached_in_memory_and_on_disk(tmp_path) -> None:
    first = linearize(hub_force="wheel", v_ref=2.0)
    assert linearize(RobotParams(), "wheel", 2) is first
    assert not first.A.flags.writeable
    from diffdrive_gym.simulation.linearize import _cache_path

    cached = _load(_cache_path(RobotParams(), "wheel", 2.0))
    assert cached is not None
    np.testing.assert_array_equal(cached["A"], first.A)
    broken = tmp_path / "broken.npz"
    broken.write_bytes(b"not an npz file")
    assert _load(broken) is None
    assert _load(tmp_path / "missing.npz") is None


@pytest.mark.parametrize("kwargs, field", [
    ({"v_ref": -1.0}, "v_ref"), ({"v_ref": float("nan")}, "v_ref"),
    ({"hub_force": "magic"}, "hub_force"), ({"params": {"r": -0.1}}, "r"),
    ({"params": {"bogus": 1.0}}, "bogus"),
])
def test_linearize_rejects_bad_input(kwargs: dict, field: str) -> None:
    with pytest.raises(ValueError, match=field):
        linearize(**kwargs)


def test_jacobians_reject_bad_shapes() -> None:
    with pytest.raises(ValueError, match="state"):
        jacobians(np.zeros(8), np.zeros(2))
    with pytest.raises(ValueError, match="volts"):
        jacobians(np.zeros(9), [np.nan, 0.0])
