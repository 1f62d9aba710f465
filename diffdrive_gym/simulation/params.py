"""Physical parameters of the robot, as a frozen, validated dataclass."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any

import numpy as np

from diffdrive_gym.simulation.layout import PARAMETER_NAMES
from diffdrive_gym.validation import check_fields, coerce_dataclass


@dataclasses.dataclass(frozen=True)
class RobotParams:
    """The robot of the post, in SI units; defaults are the post's values.

    Attributes:
        Izz: kg m^2, body moment of inertia about its vertical axis through its centre of mass.
        t_w: m, wheel thickness (solid-cylinder wheel inertia).
        m_w: kg, mass of one wheel.
        r: m, wheel radius.
        m_b: kg, body mass.
        w: m, half the wheel base (hubs at -w R.y and +w R.y).
        d: m, distance of the body's centre of mass ahead of the axle (any finite value).
        R: ohm, motor coil resistance (both motors).
        L: H, motor coil inductance (both motors).
        K1: N m/A = V s/rad, motor constant of motor 1 (wheel at -w R.y).
        K2: N m/A = V s/rad, motor constant of motor 2 (wheel at +w R.y).
    """

    Izz: float = 5.0
    t_w: float = 0.15
    m_w: float = 2.0
    r: float = 0.15
    m_b: float = 50.0
    w: float = 0.6
    d: float = 0.0
    R: float = 0.05
    L: float = 1e-4
    K1: float = 1.0
    K2: float = 1.0

    def __post_init__(self) -> None:
        check_fields(self, finite_only=("d",))  # d may be behind the axle; the rest are > 0

    @classmethod
    def coerce(cls, params: RobotParams | Mapping[str, Any] | None) -> RobotParams:
        """Accept a RobotParams, a mapping of field overrides, or None (the defaults)."""
        return coerce_dataclass(cls, params, "params")

    def replace(self, **changes: float) -> RobotParams:
        """A copy with some fields changed (validated again)."""
        unknown = sorted(set(changes) - set(PARAMETER_NAMES))
        if unknown:
            raise ValueError(
                f"RobotParams has no field(s) {unknown}; fields: {list(PARAMETER_NAMES)}"
            )
        return dataclasses.replace(self, **changes)

    def to_array(self) -> np.ndarray:
        """The parameters as a float64 vector in ``layout.PARAMETER_NAMES`` order, shape (11,)."""
        return np.array([getattr(self, name) for name in PARAMETER_NAMES], dtype=np.float64)


assert tuple(f.name for f in dataclasses.fields(RobotParams)) == PARAMETER_NAMES
