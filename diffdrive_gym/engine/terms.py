"""A task's named parts: observation, reward and termination terms.

Each term is one small ``@kernel`` function with a name, a docstring that states its
unit, and its own settings (``params``, passed to the function after the fixed
arguments, in order). Every term function has the signature::

    term(s, p, settings, errors, memory, action, *params) -> float

with s (9,) the robot's state, p (11,) its parameters (``layout`` order), ``settings``
(N_SETTINGS,), ``errors`` (N_ERRORS,) and ``memory`` (N_MEMORY,) as in
:mod:`diffdrive_gym.engine.slots`, and ``action`` (2,) the action applied in this step
(clipped to [-1, 1]; zeros at reset). ``memory`` still holds the previous step's action
while rewards and terminations are computed; observations see it updated.

:mod:`diffdrive_gym.engine.assemble` compiles the terms of a task into one batched step:

- observation k = clip(term_k(...), +-observation_bound), float32;
- reward = prod(gates) * sum(w_i sum_i) * prod(1 - w_j penalty_j), every term value in
  [0, 1], sum weights adding up to at most 1 and penalty weights in [0, 1], so the
  reward lies in [0, 1] (never negative: ending an episode early never pays);
- status = the number (from 1) of the first termination term that returns True.

The names, units and decoders of the terms are the single definition behind the
observation layout, ``info`` keys, the MDP docstrings and the agents' decoding.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from typing import Any

from diffdrive_gym.validation import FrozenMapping, finite_number

Decoder = Callable[[float, Mapping[str, float], float, float], float]
"""decode(value, params, v_ref, wheel_radius) -> the quantity in SI units."""

REWARD_KINDS = ("gate", "sum", "penalty")
OBSERVATION_BOUND = 10.0
"""Every observation component is clipped to [-10, 10]; in normal driving |.| < ~2."""


TermParams = FrozenMapping
"""A term's own settings: an immutable, hashable, ordered mapping name -> float."""


def _check_term(term: Any) -> None:
    if not (isinstance(term.name, str) and term.name.isidentifier()):
        raise ValueError(f"a term's name must be an identifier, got {term.name!r}")
    if not hasattr(term.function, "__kernel_signature__"):
        raise ValueError(f"term {term.name!r}: function must be marked with @kernel")
    if not isinstance(term.params, Mapping):
        raise ValueError(f"term {term.name!r}: params must be a mapping name -> number, "
                         f"got {term.params!r}")
    params = {key: finite_number(f"{term.name}.params[{key!r}]", value)
              for key, value in term.params.items()}
    object.__setattr__(term, "params", TermParams(params))


@dataclasses.dataclass(frozen=True)
class ObservationTerm:
    """One observation component.

    Attributes:
        name: the component's name (``observation_names``), an identifier.
        function: ``@kernel`` term function returning the scaled value.
        params: the function's own settings, by name, in argument order.
        unit: what the value means, for the MDP table (e.g. "e / 0.5 m").
        decode: the inverse of the scaling, ``decode(value, params, v_ref, r)`` -> SI.
    """

    name: str
    function: Callable
    params: Mapping[str, float] = dataclasses.field(default_factory=TermParams)
    unit: str = "-"
    decode: Decoder | None = None

    def __post_init__(self) -> None:
        _check_term(self)


@dataclasses.dataclass(frozen=True)
class RewardTerm:
    """One factor or summand of the reward (see the module docstring).

    Attributes:
        name: the term's name (``info["reward_<name>"]`` holds its value), an identifier.
        function: ``@kernel`` term function returning a value in [0, 1].
        weight: for "sum" terms the summand's weight, for "penalty" terms w in
            (1 - w value); "gate" terms multiply the reward and take weight 1.
        kind: "gate", "sum" or "penalty".
        params: the function's own settings, by name, in argument order.
    """

    name: str
    function: Callable
    weight: float = 1.0
    kind: str = "sum"
    params: Mapping[str, float] = dataclasses.field(default_factory=TermParams)

    def __post_init__(self) -> None:
        _check_term(self)
        if self.kind not in REWARD_KINDS:
            raise ValueError(f"reward term {self.name!r}: kind must be one of {REWARD_KINDS}, "
                             f"got {self.kind!r}")
        weight = finite_number(f"{self.name}.weight", self.weight)
        if not 0.0 <= weight <= 1.0 or (self.kind == "gate" and weight != 1.0):
            raise ValueError(f"reward term {self.name!r}: weight must be in [0, 1] (1 for a "
                             f"gate), got {self.weight!r}")
        object.__setattr__(self, "weight", weight)


@dataclasses.dataclass(frozen=True)
class TerminationTerm:
    """One reason to end an episode: the function returns True to terminate.

    Attributes:
        name: the reason's name (``termination_reasons``), an identifier.
        function: ``@kernel`` term function returning a bool.
        params: the function's own settings, by name, in argument order.
    """

    name: str
    function: Callable
    params: Mapping[str, float] = dataclasses.field(default_factory=TermParams)

    def __post_init__(self) -> None:
        _check_term(self)


def scaled(value: float, params: Mapping[str, float], v_ref: float, r: float) -> float:
    """Decoder of a term ``quantity / scale``."""
    return value * params["scale"]


def unscaled(value: float, params: Mapping[str, float], v_ref: float, r: float) -> float:
    """Decoder of a term that is the quantity itself."""
    return value


def relative_speed(value: float, params: Mapping[str, float], v_ref: float, r: float) -> float:
    """Decoder of ``(v - v_ref) / v_ref``: v in m/s."""
    return (1.0 + value) * v_ref


def wheel_rate(value: float, params: Mapping[str, float], v_ref: float, r: float) -> float:
    """Decoder of ``phi' / (v_ref / r)``: phi' in rad/s."""
    return value * (v_ref / r)
