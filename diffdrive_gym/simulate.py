"""Open-loop simulation of one robot: the post's experiments in one call each."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence

import numpy as np

from diffdrive_gym import core
from diffdrive_gym.layout import N_INPUTS, N_STATES, STATE_NAMES, check_hub_force
from diffdrive_gym.params import RobotParams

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


def _volts_table(voltages: Voltages, t: np.ndarray) -> np.ndarray:
    """The voltages held over each step, (len(t) - 1, 2); callables sampled at step starts."""
    if callable(voltages):
        table = np.array([np.asarray(voltages(float(tk)), dtype=np.float64) for tk in t[:-1]])
        if table.shape != (len(t) - 1, N_INPUTS):
            raise ValueError(
                f"voltages(t) must return 2 numbers (V1, V2), got shape {table.shape[1:]}"
            )
    else:
        pair = np.asarray(voltages, dtype=np.float64)
        if pair.shape != (N_INPUTS,):
            raise ValueError(
                f"voltages must be a pair (V1, V2) or a callable t -> pair, got shape {pair.shape}"
            )
        table = np.tile(pair, (len(t) - 1, 1))
    if not np.all(np.isfinite(table)):
        raise ValueError("voltages must be finite")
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
            start of each step and held over it (zero-order hold).
        t_final: s, > 0.
        params: a RobotParams, a dict of its fields, or None for the post's robot.
        hub_force: "wheel" (tau/r, default) or "seed" (r*tau, as in the post).
        dt: s, integration step and sample interval. Default: the longest step that
            divides t_final and keeps RK4 stable with margin 2 for these parameters
            (``core.stable_substeps``), at most 10 ms. Given a dt, it is shortened to
            divide t_final.
        x0: the initial state, 9 numbers in ``layout.STATE_NAMES`` order.

    Returns:
        A :class:`Trajectory` sampled every step.
    """
    params = RobotParams.coerce(params)
    check_hub_force(hub_force)
    if not (isinstance(t_final, (int, float, np.floating, np.integer))
            and math.isfinite(t_final) and t_final > 0):
        raise ValueError(f"t_final must be a finite number > 0 s, got {t_final!r}")
    if dt is None:
        v_max = max(1.0, _max_abs_voltage(voltages))
        stable_steps = core.stable_substeps(params.to_array()[None], t_final, v_max, hub_force)
        n_steps = max(stable_steps, math.ceil(t_final / MAX_DEFAULT_DT - 1e-9))
    elif not (isinstance(dt, (int, float, np.floating, np.integer)) and math.isfinite(dt)
              and 0 < dt <= t_final):
        raise ValueError(f"dt must be in (0, t_final={t_final}] s, got {dt!r}")
    else:
        n_steps = math.ceil(t_final / dt - 1e-9)
    t = np.linspace(0.0, float(t_final), n_steps + 1)
    volts = _volts_table(voltages, t)
    states = np.empty((n_steps + 1, N_STATES))
    if x0 is None:
        states[0] = 0.0
    else:
        start = np.asarray(x0, dtype=np.float64)
        if start.shape != (N_STATES,) or not np.all(np.isfinite(start)):
            raise ValueError(f"x0 must be {N_STATES} finite numbers {STATE_NAMES}, got {x0!r}")
        states[0] = start
    core.kernels(hub_force).rk4_trajectory(states, volts, params.to_array(), t[1] - t[0])
    return Trajectory(t=t, states=states, volts=volts, params=params, hub_force=hub_force)


def _max_abs_voltage(voltages: Voltages) -> float:
    """Largest |V| of a constant pair; for a callable, its value at t = 0 (a probe)."""
    sample = voltages(0.0) if callable(voltages) else voltages
    try:
        return float(np.max(np.abs(np.asarray(sample, dtype=np.float64))))
    except (TypeError, ValueError):
        return 0.0  # the table check reports the bad input
