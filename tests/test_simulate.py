"""simulate(): input validation (ValueError naming the argument) and its contract."""

from __future__ import annotations

import math

import numpy as np
import pytest

from diffdrive_gym import RobotParams, Trajectory, simulate
from diffdrive_gym.simulation.layout import HUB_FORCE_LAWS, STATE_NAMES

NAN, INF = float("nan"), float("inf")

# (id, voltages, t_final, keyword arguments, the argument the message must name)
BAD_INPUTS = [
    ("t_final=0", (1.0, 1.0), 0, {}, "t_final"),
    ("t_final<0", (1.0, 1.0), -1.0, {}, "t_final"),
    ("t_final=nan", (1.0, 1.0), NAN, {}, "t_final"),
    ("t_final=inf", (1.0, 1.0), INF, {}, "t_final"),
    ("t_final=str", (1.0, 1.0), "1", {}, "t_final"),
    ("t_final=None", (1.0, 1.0), None, {}, "t_final"),
    ("volts nan", (NAN, 1.0), 1.0, {}, "voltages"),
    ("volts 3", (1.0, 2.0, 3.0), 1.0, {}, "voltages"),
    ("volts scalar", 5.0, 1.0, {}, "voltages"),
    ("volts 2x2", [[1.0, 2.0], [3.0, 4.0]], 1.0, {}, "voltages"),
    ("volts empty", (), 1.0, {}, "voltages"),
    ("volts None", None, 1.0, {}, "voltages"),
    ("callable 3", lambda t: (1.0, 2.0, 3.0), 1.0, {}, "voltages"),
    ("callable scalar", lambda t: 1.0, 1.0, {}, "voltages"),
    ("callable None", lambda t: None, 1.0, {}, "voltages"),
    ("callable nan", lambda t: (NAN, 1.0), 1.0, {}, "voltages"),
    ("callable later nan", lambda t: (1.0, 1.0) if t < 0.5 else (NAN, 1.0), 1.0, {},
     "voltages"),
    ("dt=0", (1.0, 1.0), 1.0, {"dt": 0.0}, "dt"),
    ("dt<0", (1.0, 1.0), 1.0, {"dt": -1e-3}, "dt"),
    ("dt=nan", (1.0, 1.0), 1.0, {"dt": NAN}, "dt"),
    ("dt=inf", (1.0, 1.0), 1.0, {"dt": INF}, "dt"),
    ("dt>t_final", (1.0, 1.0), 1.0, {"dt": 2.0}, "dt"),
    ("dt=str", (1.0, 1.0), 1.0, {"dt": "0.1"}, "dt"),
    ("x0 short", (1.0, 1.0), 1.0, {"x0": [0.0] * 8}, "x0"),
    ("x0 long", (1.0, 1.0), 1.0, {"x0": [0.0] * 10}, "x0"),
    ("x0 nan", (1.0, 1.0), 1.0, {"x0": [0.0] * 8 + [NAN]}, "x0"),
    ("x0 inf", (1.0, 1.0), 1.0, {"x0": [INF] + [0.0] * 8}, "x0"),
    ("x0 2-D", (1.0, 1.0), 1.0, {"x0": np.zeros((1, 9))}, "x0"),
    ("hub_force", (1.0, 1.0), 1.0, {"hub_force": "ground"}, "hub_force"),
    ("hub_force None", (1.0, 1.0), 1.0, {"hub_force": None}, "hub_force"),
    ("hub_force case", (1.0, 1.0), 1.0, {"hub_force": "Wheel"}, "hub_force"),
    ("params key", (1.0, 1.0), 1.0, {"params": {"Q": 1.0}}, "params"),
    ("params type", (1.0, 1.0), 1.0, {"params": [1.0, 2.0]}, "params"),
    ("params value", (1.0, 1.0), 1.0, {"params": {"L": -1.0}}, "RobotParams.L"),
]


@pytest.mark.parametrize("voltages, t_final, kwargs, field",
                         [case[1:] for case in BAD_INPUTS], ids=[case[0] for case in BAD_INPUTS])
def test_bad_input_raises_value_error_naming_it(voltages, t_final, kwargs, field) -> None:
    with pytest.raises(ValueError, match=field):
        simulate(voltages, t_final, **kwargs)


# Bad input whose natural numpy error would not name the argument.
UNNAMED = [
    ("volts inf", (INF, 1.0), 1.0, {}, "voltages"),  # was LinAlgError from stable_substeps
    ("volts -inf", (1.0, -INF), 1.0, {}, "voltages"),
    ("callable inf", lambda t: (INF, 1.0), 1.0, {}, "voltages"),
    ("volts str", ("a", "b"), 1.0, {}, "voltages"),  # numpy's "could not convert"
    ("callable later 3", lambda t: (1.0, 1.0) if t < 0.5 else (1.0, 2.0, 3.0), 1.0, {},
     "voltages"),  # numpy's "inhomogeneous shape"
    ("x0 str", (1.0, 1.0), 1.0, {"x0": "abc"}, "x0"),
]


@pytest.mark.parametrize("voltages, t_final, kwargs, field",
                         [case[1:] for case in UNNAMED], ids=[case[0] for case in UNNAMED])
def test_bad_input_named_not_numpys_message(voltages, t_final, kwargs, field) -> None:
    with pytest.raises(ValueError, match=field):
        simulate(voltages, t_final, **kwargs)


def test_bool_t_final_rejected() -> None:
    with pytest.raises(ValueError, match="t_final"):
        simulate((1.0, 1.0), True)


def test_explicit_dt_too_long_for_stiff_robot() -> None:
    stiff = RobotParams(L=1e-5, R=1.0)  # electrical pole near -1e5 1/s
    try:
        trajectory = simulate((24.0, 20.0), 0.05, params=stiff, dt=1e-3)
    except ValueError as error:
        assert "dt" in str(error)
    else:
        assert np.all(np.isfinite(trajectory.states))


def test_trajectory_shapes_and_names() -> None:
    trajectory = simulate((24.0, 20.0), 1.0, dt=0.01)
    assert isinstance(trajectory, Trajectory)
    assert trajectory.t.shape == (101,)
    assert trajectory.states.shape == (101, 9)
    assert trajectory.volts.shape == (100, 2)
    assert trajectory.state_names == STATE_NAMES
    assert trajectory.t[0] == 0.0 and trajectory.t[-1] == 1.0
    np.testing.assert_allclose(np.diff(trajectory.t), 0.01, rtol=1e-12)
    np.testing.assert_array_equal(trajectory.volts, np.tile([24.0, 20.0], (100, 1)))
    assert trajectory.params == RobotParams() and trajectory.hub_force == "wheel"
    for k, name in enumerate(STATE_NAMES):
        np.testing.assert_array_equal(trajectory[name], trajectory.states[:, k])
    np.testing.assert_array_equal(trajectory.states[0], np.zeros(9))
    assert np.all(np.isfinite(trajectory.states))


def test_dt_is_shortened_to_divide_t_final() -> None:
    trajectory = simulate((24.0, 24.0), 1.0, dt=0.3)
    np.testing.assert_allclose(trajectory.t, [0.0, 0.25, 0.5, 0.75, 1.0])


def test_default_dt_divides_t_final_and_is_stable() -> None:
    trajectory = simulate((24.0, 24.0), 1.0)
    steps = np.diff(trajectory.t)
    assert trajectory.t[-1] == 1.0
    np.testing.assert_allclose(steps, steps[0], rtol=1e-9)
    assert steps[0] <= 2.83 / 500.0  # inside RK4's limit for the -R/L = -500 1/s pole


@pytest.mark.parametrize("hub_force", HUB_FORCE_LAWS)
def test_params_as_dict_equals_params_instance(hub_force: str) -> None:
    as_dict = simulate((24.0, 20.0), 0.5, params={"K2": 0.99, "d": 0.1}, hub_force=hub_force)
    as_instance = simulate((24.0, 20.0), 0.5, params=RobotParams(K2=0.99, d=0.1),
                           hub_force=hub_force)
    np.testing.assert_array_equal(as_dict.states, as_instance.states)
    assert as_dict.params == RobotParams(K2=0.99, d=0.1) and as_dict.hub_force == hub_force


@pytest.mark.parametrize("hub_force", HUB_FORCE_LAWS)
def test_constant_callable_equals_constant_pair(hub_force: str) -> None:
    constant = simulate((24.0, 20.0), 2.0, hub_force=hub_force)
    scheduled = simulate(lambda t: (24.0, 20.0), 2.0, hub_force=hub_force)
    np.testing.assert_array_equal(scheduled.t, constant.t)
    np.testing.assert_array_equal(scheduled.states, constant.states)
    np.testing.assert_array_equal(scheduled.volts, constant.volts)


def test_callable_is_a_zero_order_hold_at_step_starts() -> None:
    """A schedule switching at 0.5 s equals two runs joined at 0.5 s; samples at step starts."""
    seen = []

    def schedule(t: float):
        seen.append(t)
        return (24.0, 24.0) if t < 0.5 - 1e-9 else (0.0, 12.0)

    dt = 1e-3
    switched = simulate(schedule, 1.0, dt=dt)
    np.testing.assert_allclose(seen[-1000:], switched.t[:-1], atol=1e-15)
    first = simulate((24.0, 24.0), 0.5, dt=dt)
    second = simulate((0.0, 12.0), 0.5, dt=dt, x0=first.states[-1])
    np.testing.assert_allclose(switched.states[500], first.states[-1], rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(switched.states[-1], second.states[-1], rtol=1e-12, atol=1e-12)
    assert switched.volts[499].tolist() == [24.0, 24.0] and switched.volts[500].tolist() == [0, 12]


def test_x0_is_honoured() -> None:
    """Start at (1, 2) heading +y: the straight run is the one from the origin, rotated."""
    x0 = np.zeros(9)
    x0[:5] = (1.0, 2.0, math.pi / 2, 0.3, -0.7)
    from_origin = simulate((20.0, 20.0), 2.0, dt=1e-3)
    moved = simulate((20.0, 20.0), 2.0, dt=1e-3, x0=x0)
    np.testing.assert_array_equal(moved.states[0], x0)
    distance = from_origin["x"]
    np.testing.assert_allclose(moved["x"], 1.0 - from_origin["y"], atol=1e-9)
    np.testing.assert_allclose(moved["y"], 2.0 + distance, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(moved["phi1"], 0.3 + from_origin["phi1"], rtol=1e-12)
    np.testing.assert_allclose(moved.states[:, 5:], from_origin.states[:, 5:], rtol=1e-12)
    assert distance[-1] > 1.0


def test_x0_with_speed_and_current_coasts() -> None:
    """Moving start, zero volts: the robot coasts forward and the currents brake it."""
    x0 = np.zeros(9)
    x0[[5, 6, 7, 8]] = (10.0, 10.0, -5.0, -5.0)
    trajectory = simulate((0.0, 0.0), 1.0, dt=1e-3, x0=x0)
    assert trajectory.states[0].tolist() == x0.tolist()
    assert trajectory["x"][-1] > 0.0
    assert abs(trajectory["phi1_dot"][-1]) < 10.0
