"""Open-loop simulation of one robot: the post's experiments in one call each."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence

import numpy as np

from diffdrive_gym.simulation import core
from diffdrive_gym.simulation.layout import N_INPUTS, N_STATES, STATE_NAMES, check_hub_force
from diffdrive_gym.simulation.params import RobotParams
from diffdrive_gym.validation import is_real

MAX_DEFAULT_DT = 0.01
"""s, the default step is the RK4-stable step (margin 2) but never longer than this."""

Voltages = Sequence[float] | np.ndarray | Callable[[float], Sequence[float]]


@dataclasses.dataclass(frozen=True)
class Trajectory:
    """A simulated run.

    Attributes:
        t: (n,) s, sample times, t[0] = 0, t[-1] = t_final.
        states: (n, 9) the state at each sample, columns named by ``state_names``.
        volts: (n - 1, 2) V, the voltages held over each step.
        state_names: the 9 state names (``layout.STATE_NAMES``).
        params: the robot's parameters.
        hub_force: the force law used.
    """

    t: np.ndarray
    states: np.ndarray
    volts: np.ndarray
    params: RobotParams
    hub_force: str
    state_names: tuple[str, ...] = STATE_NAMES

    def __getitem__(self, name: str) -> np.ndarray:
        """A state's time series by name, e.g. ``traj["y"]``."""
        return self.states[:, self.state_names.index(name)]


def _voltage_pair(value: object, where: str) -> np.ndarray:
    """``value`` as finite (V1, V2) float64, or a ValueError saying what ``where`` gave."""
    try:
        pair = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{where} must be 2 finite numbers (V1, V2) in volts, got {value!r}") \
            from None
    if pair.shape != (N_INPUTS,) or not np.all(np.isfinite(pair)):
        raise ValueError(f"{where} must be 2 finite numbers (V1, V2) in volts, got {value!r}")
    return pair


def _volts_table(voltages: Voltages, t: np.ndarray) -> np.ndarray:
    """The voltages held over each step, (len(t) - 1, 2); callables sampled at step starts."""
    if callable(voltages):
        return np.array([_voltage_pair(voltages(float(tk)), f"voltages({float(tk):g})")
                         for tk in t[:-1]])
    table = np.empty((len(t) - 1, N_INPUTS))
    table[:] = _voltage_pair(voltages, "voltages")
    return table


def simulate(
    voltages: Voltages,
    t_final: float,
    *,
    params: RobotParams | dict | None = None,
    hub_force: str = "wheel",
    dt: float | None = None,
    x0: Sequence[float] | np.ndarray | None = None,
) -> Trajectory:
    """Simulate one robot from ``x0`` (default: at rest at the origin) for ``t_final`` s.

    Args:
        voltages: constant (V1, V2) in volts, or a callable t -> (V1, V2) sampled at the
            start of each sample interval and held over it (zero-order hold).
        t_final: s, > 0.
        params: a RobotParams, a dict of its fields, or None for the post's robot.
        hub_force: "wheel" (tau/r, default) or "post" (r*tau, as in the post).
        dt: s, sample interval. Default: the longest step that divides t_final and keeps
            RK4 stable with margin 2 for these parameters (``core.stable_substeps``), at
            most 10 ms, one RK4 step per sample. A given dt is shortened to divide
            t_final, and each interval is split into as many RK4 substeps as stability
            needs, so no dt can make the integration blow up.
        x0: the initial state, 9 numbers in ``layout.STATE_NAMES`` order.

    Returns:
        A :class:`Trajectory` sampled every dt.
    """
    params = RobotParams.coerce(params)
    hub_force = check_hub_force(hub_force)
    if not (is_real(t_final) and math.isfinite(t_final) and t_final > 0):
        raise ValueError(f"t_final must be a finite number > 0 s, got {t_final!r}")
    t_final = float(t_final)
    first_volts = _voltage_pair(voltages(0.0) if callable(voltages) else voltages,
                                "voltages(0)" if callable(voltages) else "voltages")
    if dt is not None and not (is_real(dt) and math.isfinite(dt) and 0 < dt <= t_final):
        raise ValueError(f"dt must be a number in (0, t_final={t_final}] s, got {dt!r}")
    start = _initial_state(x0)
    v_max = max(1.0, float(np.max(np.abs(first_volts))))
    rows = params.to_array()[None]
    if dt is None:
        n_steps = max(core.stable_substeps(rows, t_final, v_max, hub_force),
                      math.ceil(t_final / MAX_DEFAULT_DT - 1e-9))
        n_sub = 1
    else:
        n_steps = math.ceil(t_final / dt - 1e-9)
        n_sub = core.stable_substeps(rows, t_final / n_steps, v_max, hub_force)
    t = np.linspace(0.0, t_final, n_steps + 1)
    volts = _volts_table(voltages, t)
    states = np.empty((n_steps + 1, N_STATES))
    states[0] = start
    h = (t[1] - t[0]) / n_sub
    core.kernels(hub_force).rk4_trajectory(states, volts, params.to_array(), h, n_sub)
    return Trajectory(t=t, states=states, volts=volts, params=params, hub_force=hub_force)


def _initial_state(x0: Sequence[float] | np.ndarray | None) -> np.ndarray:
    """x0 as 9 finite float64 numbers (default: at rest at the origin)."""
    if x0 is None:
        return np.zeros(N_STATES)
    message = f"x0 must be {N_STATES} finite numbers {STATE_NAMES}, got {x0!r}"
    try:
        start = np.asarray(x0, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(message) from None
    if start.shape != (N_STATES,) or not np.all(np.isfinite(start)):
        raise ValueError(message)
    return start
