"""RobotParams: the post's values as defaults, and a ValueError naming the field for bad input."""

from __future__ import annotations

import dataclasses
import re

import numpy as np
import pytest

from diffdrive_gym import RobotParams
from diffdrive_gym.simulation.layout import PARAMETER_NAMES

POST_VALUES = {"Izz": 5.0, "t_w": 0.15, "m_w": 2.0, "r": 0.15, "m_b": 50.0, "w": 0.6,
               "d": 0.0, "R": 0.05, "L": 1e-4, "K1": 1.0, "K2": 1.0}
POSITIVE_FIELDS = [name for name in PARAMETER_NAMES if name != "d"]
NOT_A_NUMBER = ["1.0", None, True, False, 1 + 2j, [1.0], np.array([1.0]), {"value": 1.0}]
NON_FINITE = [float("nan"), float("inf"), -float("inf"), np.float64("nan")]


def names_field(field: str) -> str:
    """A regex matching a message that names ``RobotParams.<field>``."""
    return re.escape(f"RobotParams.{field}")


def test_defaults_are_the_posts_values() -> None:
    params = RobotParams()
    assert dataclasses.asdict(params) == POST_VALUES
    np.testing.assert_array_equal(params.to_array(), [POST_VALUES[n] for n in PARAMETER_NAMES])
    assert params.to_array().dtype == np.float64 and params.to_array().shape == (11,)


def test_frozen_and_numbers_become_floats() -> None:
    params = RobotParams(L=np.float32(0.5), m_b=np.int64(40), K1=2)
    assert (params.L, params.m_b, params.K1) == (0.5, 40.0, 2.0)
    assert all(type(getattr(params, name)) is float for name in PARAMETER_NAMES)
    with pytest.raises(dataclasses.FrozenInstanceError):
        params.L = 1.0  # type: ignore[misc]


@pytest.mark.parametrize("field", POSITIVE_FIELDS)
@pytest.mark.parametrize("value", [0, 0.0, -1e-9, -1.0])
def test_non_positive_values_rejected(field: str, value: float) -> None:
    with pytest.raises(ValueError, match=names_field(field)) as info:
        RobotParams(**{field: value})
    assert "> 0" in str(info.value)


@pytest.mark.parametrize("field", PARAMETER_NAMES)
@pytest.mark.parametrize("value", NON_FINITE, ids=["nan", "inf", "-inf", "np.nan"])
def test_non_finite_values_rejected(field: str, value: float) -> None:
    with pytest.raises(ValueError, match=names_field(field)) as info:
        RobotParams(**{field: value})
    assert "finite" in str(info.value)


@pytest.mark.parametrize("field", PARAMETER_NAMES)
@pytest.mark.parametrize("value", NOT_A_NUMBER, ids=repr)
def test_non_numbers_rejected(field: str, value: object) -> None:
    with pytest.raises(ValueError, match=names_field(field)):
        RobotParams(**{field: value})


@pytest.mark.parametrize("d", [0, 0.0, -0.3, 0.25, -1e-12])
def test_d_may_be_zero_or_negative(d: float) -> None:
    """The centre of mass may sit on, ahead of or behind the axle."""
    assert RobotParams(d=d).d == float(d)


def test_tiny_positive_values_are_valid() -> None:
    """Extreme but physical robots are allowed (the core picks a stable step for them)."""
    params = RobotParams(L=1e-5, R=1.0, Izz=1e-3, m_w=1e-2, m_b=0.1, t_w=1e-3, r=1e-2)
    assert params.L == 1e-5


def test_coerce_accepts_none_instances_and_dicts() -> None:
    assert RobotParams.coerce(None) == RobotParams()
    params = RobotParams(K2=0.99)
    assert RobotParams.coerce(params) is params
    assert RobotParams.coerce({"K2": 0.99, "d": 0.1}) == RobotParams(K2=0.99, d=0.1)


def test_coerce_rejects_unknown_keys_and_lists_the_allowed_ones() -> None:
    with pytest.raises(ValueError, match="K3") as info:
        RobotParams.coerce({"K3": 1.0, "L": 1e-4})
    message = str(info.value)
    assert all(name in message for name in PARAMETER_NAMES)


def test_coerce_validates_dict_values() -> None:
    with pytest.raises(ValueError, match=names_field("L")):
        RobotParams.coerce({"L": -1e-4})


@pytest.mark.parametrize("value", ["L=1e-4", [1.0] * 11, 5.0], ids=repr)
def test_coerce_rejects_other_types(value: object) -> None:
    with pytest.raises(ValueError, match="params"):
        RobotParams.coerce(value)


def test_replace_validates_again() -> None:
    assert RobotParams().replace(K2=0.99).K2 == 0.99
    with pytest.raises(ValueError, match=names_field("K1")):
        RobotParams().replace(K1=-1.0)


def test_coerce_unknown_keys_of_mixed_types() -> None:
    with pytest.raises(ValueError, match="unknown"):
        RobotParams.coerce({1: 1.0, "Q": 2.0})


def test_replace_rejects_unknown_fields() -> None:
    with pytest.raises(ValueError, match="K9"):
        RobotParams().replace(K9=1.0)
