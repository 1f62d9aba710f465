"""How agents read a tracking task's observation: :class:`TrackingMeasurement`, decoded
term by term (each observation term's ``decode``), for one observation or a batch (one
row per robot of a vector env) by the same code."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence

import numpy as np

from diffdrive_gym.engine.terms import (
    ObservationTerm,
    check_observations,
    column_pairs,
    measurement_row,
)


@dataclasses.dataclass(frozen=True)
class TrackingMeasurement:
    """A tracking task's observation decoded into SI units: each field as listed for one
    observation; for a batch (n, n_obs) each gains a leading row axis ((n,), (n, 2); the
    preview's curvatures (n, k)).

    Attributes:
        cross_track_error: m, left of the reference > 0.
        heading_error: rad, in (-pi, pi].
        speed: m/s, forward speed of the wheel-base centre.
        yaw_rate: rad/s.
        wheel_rates: (2,) rad/s, phi1', phi2'.
        currents: (2,) A, i1, i2.
        previous_action: (2,) the last applied action, in [-1, 1].
        cross_track_integral: m s, the env's integral of the cross-track error.
        values: every observation component decoded, by name (the task's terms).
        curvature_preview: (distances m ahead of the foot point, curvatures 1/m) of the
            reference, or None if the task observes no curvature (the line).
    """

    cross_track_error: float
    heading_error: float
    speed: float
    yaw_rate: float
    wheel_rates: np.ndarray
    currents: np.ndarray
    previous_action: np.ndarray
    cross_track_integral: float
    values: dict[str, float]
    curvature_preview: tuple[np.ndarray, np.ndarray] | None = None

    def row(self, j: int) -> TrackingMeasurement:
        """Row j of a batch's measurement, as one observation's (floats, (2,) arrays)."""
        return measurement_row(self, j)



@dataclasses.dataclass(frozen=True)
class TrackingDecoder:
    """``decode(obs) -> TrackingMeasurement`` for a tracking task's observation terms
    (a plain object, so agents that hold one pickle, e.g. inside a checkpointed env).

    Attributes:
        terms: the task's observation terms, in observation order.
        v_ref: m/s, the task's target speed (the speed and wheel-rate scales).
        wheel_radius: m, the nominal robot's wheel radius.
        preview: (observation name, m ahead) of the curvature readings, if any.
    """

    terms: tuple[ObservationTerm, ...]
    v_ref: float
    wheel_radius: float
    preview: tuple[tuple[str, float], ...] = ()
    index: dict[str, int] = dataclasses.field(init=False, repr=False, compare=False)
    """Observation name -> its index (derived from ``terms``)."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "index", {term.name: k for k, term in enumerate(self.terms)})

    def __call__(self, obs: np.ndarray) -> TrackingMeasurement:
        """One observation (n_obs,) decoded, or a batch (n, n_obs) with a leading row
        axis on every field; ValueError for another shape or a non-finite value."""
        rows, single = self.batch(obs)
        measurement = self.rows(rows)
        return measurement.row(0) if single else measurement

    def batch(self, obs: np.ndarray) -> tuple[np.ndarray, bool]:
        """``obs`` checked, as float64 (n, n_obs), and whether it was one observation."""
        return check_observations(obs, len(self.terms))

    def rows(self, o: np.ndarray) -> TrackingMeasurement:
        """A checked batch, float64 (n, n_obs), decoded: every field with a row axis."""
        values = {}
        for k, term in enumerate(self.terms):
            if term.decode is not None:
                values[term.name] = term.decode(o[:, k], term.params, self.v_ref,
                                                self.wheel_radius)
        index = self.index
        present = [(name, ahead) for name, ahead in self.preview if name in index]
        curvatures = None
        if present:
            curvatures = (np.array([ahead for _, ahead in present]),
                          np.stack([values[name] for name, _ in present], axis=-1))
        return TrackingMeasurement(
            cross_track_error=values["cross_track_error"],
            heading_error=np.arctan2(o[:, index["sin_heading_error"]],
                                     o[:, index["cos_heading_error"]]),
            speed=values["speed_error"],
            yaw_rate=values["yaw_rate"],
            wheel_rates=column_pairs(values["wheel_rate_1"], values["wheel_rate_2"]),
            currents=column_pairs(values["current_1"], values["current_2"]),
            previous_action=column_pairs(values["previous_action_1"], values["previous_action_2"]),
            cross_track_integral=values["cross_track_integral"],
            values=values,
            curvature_preview=curvatures,
        )


def tracking_decoder(terms: Sequence[ObservationTerm], v_ref: float, wheel_radius: float,
                     preview: Sequence[tuple[str, float]] = ()
                     ) -> Callable[[np.ndarray], TrackingMeasurement]:
    """``decode(obs) -> TrackingMeasurement`` for a tracking task's observation terms;
    ``preview``: (observation name, m ahead) of the curvature readings, if any."""
    return TrackingDecoder(tuple(terms), float(v_ref), float(wheel_radius),
                           tuple((str(name), float(ahead)) for name, ahead in preview))
