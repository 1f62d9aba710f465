"""Trajectories: the post's three experiments against scipy, its headline, and stiffness.

``simulate()`` (fixed-step RK4 in the compiled core) is compared with scipy's
``solve_ivp`` (DOP853, rtol 1e-10) integrating the same equations through the plain-numpy
evaluator ``codegen.numpy_rhs``. simulate's default step is used as it is (the longest
RK4-stable one, 2.79 ms under "post" and 2.99 ms under "wheel" for the post's robot):
its end positions agree with DOP853 to <= 4.9e-7 m (worst: "wheel", d = 0.1, the 30 s
circle), inside the 1e-6 m required; with dt = 1 ms the worst is 2.7e-9 m.
"""

from __future__ import annotations

import functools
import signal

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from diffdrive_gym import RobotParams, simulate
from diffdrive_gym.simulation import codegen, core
from diffdrive_gym.simulation.layout import HUB_FORCE_LAWS, STATE_NAMES

EXPERIMENTS = {
    # name: (voltages V, t_final s, RobotParams overrides) -- the post's In [25]-[27]
    "circle_24_20V_30s": ((24.0, 20.0), 30.0, {}),
    "straight_20V_10s": ((20.0, 20.0), 10.0, {}),
    "drift_K2_0.99_24V_10s": ((24.0, 24.0), 10.0, {"K2": 0.99}),
}
CASES = tuple((law, d) for law in HUB_FORCE_LAWS for d in (0.0, 0.1))
END_TOLERANCE = 1e-6  # m
Y = STATE_NAMES.index("y")
THETA = STATE_NAMES.index("theta")


def stacked_rhs(cases, volts_rows: np.ndarray, params_rows: np.ndarray):
    """f(t, z) for several robots (law, volts, params) stacked in one vector z (n * 9,).

    cases: the hub-force law of each robot; volts_rows (n, 2), params_rows (n, 11). Rows
    of the same law go through one ``codegen.numpy_rhs`` call (its cost, ~90 us, hardly
    depends on the batch size, so stacking divides the reference's run time).
    """
    laws = sorted(set(cases))
    functions = {law: codegen.numpy_rhs(law) for law in laws}
    rows = {law: np.flatnonzero(np.array(cases) == law) for law in laws}

    def rhs(_t: float, z: np.ndarray) -> np.ndarray:
        states = z.reshape(len(cases), 9)
        out = np.empty_like(states)
        for law, k in rows.items():
            out[k] = functions[law](states[k], volts_rows[k], params_rows[k])
        return out.reshape(-1)

    return rhs


def dop853(cases, volts_rows, params_rows, start: np.ndarray, t_span) -> np.ndarray:
    """Stacked states (n, 9) at t_span[1] by DOP853, rtol 1e-10, atol 1e-12."""
    solution = solve_ivp(stacked_rhs(cases, volts_rows, params_rows), t_span,
                         start.reshape(-1), method="DOP853", rtol=1e-10, atol=1e-12)
    assert solution.success, solution.message
    return solution.y[:, -1].reshape(len(cases), 9)


@functools.cache
def reference_end_states() -> dict[tuple[str, str, float], np.ndarray]:
    """End state (9,) of every (experiment, law, d) by DOP853 on ``codegen.numpy_rhs``.

    All 12 robots are integrated as one stacked system over [0, 10] s, then the four
    30 s ones continue alone from 10 s (a restart, no interpolation). The shared step is
    the smallest any robot needs; the RMS error norm over the stack can let one robot's
    error reach sqrt(12) times its own tolerance, still ~1e-9 m, far below 1e-6 m.
    """
    keys = [(name, law, d) for name in EXPERIMENTS for law, d in CASES]
    laws = [law for _, law, _ in keys]
    volts = np.array([EXPERIMENTS[name][0] for name, _, _ in keys], dtype=np.float64)
    params = np.array([RobotParams(d=d, **EXPERIMENTS[name][2]).to_array()
                       for name, _, d in keys])
    states = dop853(laws, volts, params, np.zeros((len(keys), 9)), (0.0, 10.0))
    longer = np.flatnonzero([EXPERIMENTS[name][1] > 10.0 for name, _, _ in keys])
    assert all(EXPERIMENTS[keys[k][0]][1] == 30.0 for k in longer)
    states[longer] = dop853([laws[k] for k in longer], volts[longer], params[longer],
                            states[longer], (10.0, 30.0))
    return {key: states[k] for k, key in enumerate(keys)}


@pytest.mark.parametrize("hub_force, d", CASES)
@pytest.mark.parametrize("experiment", EXPERIMENTS)
def test_simulate_matches_solve_ivp(experiment: str, hub_force: str, d: float) -> None:
    """End position of simulate() (default dt) within 1e-6 m of DOP853 on the same equations."""
    voltages, t_final, overrides = EXPERIMENTS[experiment]
    trajectory = simulate(voltages, t_final, params=RobotParams(d=d, **overrides),
                          hub_force=hub_force)
    reference = reference_end_states()[(experiment, hub_force, d)]
    assert trajectory.t[-1] == t_final
    distance = np.hypot(*(trajectory.states[-1, :2] - reference[:2]))
    assert distance <= END_TOLERANCE, f"end position off by {distance:.3g} m"
    # The wheel rates and currents agree too (relative to their size).
    np.testing.assert_allclose(trajectory.states[-1, 5:], reference[5:], rtol=1e-7, atol=1e-6)
    # The robot really moved: the comparison is not between two resting robots.
    assert np.hypot(*reference[:2]) > 5.0


def test_post_headline_drift() -> None:
    """The post: with K2 = 0.99 at 24/24 V the robot is "2.5 m off course" after 10 s."""
    trajectory = simulate((24.0, 24.0), 10.0, params=RobotParams(K2=0.99), hub_force="post")
    drift = trajectory.states[-1, Y]
    assert 2.3 <= abs(drift) <= 2.6, f"|y(10 s)| = {abs(drift):.4f} m"
    assert drift < 0  # the weaker motor 2 sits at +w R.y: the robot veers right


@pytest.mark.parametrize("hub_force", HUB_FORCE_LAWS)
@pytest.mark.parametrize("d", [0.0, 0.1])
@pytest.mark.parametrize("volts", [20.0, 24.0])
def test_equal_motors_drive_straight(hub_force: str, d: float, volts: float) -> None:
    """Equal motors and equal voltages: y and theta stay zero (|y| < 1e-9 m) all along."""
    trajectory = simulate((volts, volts), 10.0, params=RobotParams(d=d), hub_force=hub_force)
    assert np.max(np.abs(trajectory.states[:, Y])) < 1e-9
    assert np.max(np.abs(trajectory.states[:, THETA])) < 1e-12
    assert trajectory.states[-1, 0] > 20.0


# Extreme but valid: a 10x faster electrical pole than the post's, a 20x larger
# resistance, a light and small robot. The fastest pole sits near -1e5 1/s.
STIFF = RobotParams(L=1e-5, R=1.0, Izz=0.01, m_w=0.1, t_w=0.02, r=0.05, m_b=1.0, w=0.1,
                    d=0.02, K2=0.99)


@pytest.mark.parametrize("hub_force", HUB_FORCE_LAWS)
def test_stiff_parameters_stay_finite_and_accurate(hub_force: str) -> None:
    """simulate() picks a stable step for the stiff robot and matches Radau (rtol 1e-10).

    Radau (implicit) instead of DOP853: explicit DOP853 needs ~1e5 steps here. Tolerance:
    simulate's step (about 14 us) resolves every slow time scale (>= 1 ms) with RK4 local
    errors ~(h / tau)^5 < 1e-10, and the fast electrical transients are damped by RK4
    itself (|R(h lambda)| < 1); so 1e-6 m on positions and 1e-6 relative on all states
    is a generous bound (measured: < 1e-11).
    """
    voltages, t_final = np.array([24.0, 20.0]), 0.5
    trajectory = simulate(tuple(voltages), t_final, params=STIFF, hub_force=hub_force)
    assert np.all(np.isfinite(trajectory.states))
    rhs = codegen.numpy_rhs(hub_force)
    p = STIFF.to_array()
    solution = solve_ivp(lambda _t, s: rhs(s[None], voltages[None], p[None])[0],
                         (0.0, t_final), np.zeros(9), method="Radau", rtol=1e-10, atol=1e-12)
    assert solution.success, solution.message
    reference = solution.y[:, -1]
    assert np.hypot(*(trajectory.states[-1, :2] - reference[:2])) <= 1e-6
    np.testing.assert_allclose(trajectory.states[-1], reference, rtol=1e-6, atol=1e-6)
    assert np.hypot(*reference[:2]) > 0.1  # it moved


def numerical_jacobian(rhs, state: np.ndarray, volts: np.ndarray, params: np.ndarray):
    """d f / d state (9, 9) by central differences of ``rhs`` (one batched call)."""
    steps = 1e-6 * np.maximum(1.0, np.abs(state))
    probes = np.concatenate([state + np.diag(steps), state - np.diag(steps)])
    values = rhs(probes, volts[None], params[None])
    return ((values[:9] - values[9:]) / (2.0 * steps[:, None])).T


@pytest.mark.parametrize("hub_force", HUB_FORCE_LAWS)
@pytest.mark.parametrize("params", [RobotParams(), STIFF], ids=["post", "stiff"])
def test_stable_substeps_keep_rk4_stable(hub_force: str, params: RobotParams) -> None:
    """For the chosen substep h, |R(margin * lambda * h)| <= 1 at states along a run.

    The eigenvalues come from central differences of ``codegen.numpy_rhs`` at states
    sampled along an actual trajectory (not the package's probe states). The choice is
    also the fewest substeps: one fewer breaks the margin at the package's probe states.
    """
    control_dt, v_max, margin = 0.05, 24.0, core.STABILITY_MARGIN
    p = params.to_array()
    n = core.stable_substeps(p[None], control_dt, v_max, hub_force)
    h = control_dt / n
    volts = np.array([v_max, -v_max / 2])
    trajectory = simulate(tuple(volts), 0.5, params=params, hub_force=hub_force, dt=h)
    assert np.all(np.isfinite(trajectory.states))
    rhs = codegen.numpy_rhs(hub_force)
    samples = trajectory.states[:: max(1, len(trajectory.t) // 20)]
    eigenvalues = np.concatenate([
        np.linalg.eigvals(numerical_jacobian(rhs, s, volts, p)) for s in samples
    ])
    assert np.max(np.abs(eigenvalues)) > 100.0  # the electrical pole is in there
    assert np.max(core.rk4_stability(margin * eigenvalues * h)) <= 1.0 + 1e-9
    if n > 1:
        probe_eigenvalues = core.fastest_eigenvalues(p[None], v_max, hub_force)
        fewer = control_dt / (n - 1)
        assert np.max(core.rk4_stability(margin * probe_eigenvalues * fewer)) > 1.0


@pytest.mark.skipif(not hasattr(signal, "SIGALRM"), reason="needs SIGALRM to stop a hang")
def test_stable_substeps_terminates_with_an_unstable_mode() -> None:
    """simulate()'s default step must exist for a robot with an unstable (physical) mode."""
    params = RobotParams(d=-0.2).to_array()[None]
    assert np.max(core.fastest_eigenvalues(params, 20.0, "post").real) > 1.0

    def give_up(_signum, _frame):
        raise TimeoutError("core.stable_substeps did not return within 5 s")

    previous = signal.signal(signal.SIGALRM, give_up)
    signal.alarm(5)
    try:
        n = core.stable_substeps(params, 1.0, 20.0, "post")
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)
    assert 1 <= n < 10_000
