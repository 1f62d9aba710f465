"""The post's way: constant voltages, no feedback."""

from __future__ import annotations

from typing import Any

import numpy as np

from agents.base import Agent


class OpenLoopAgent(Agent):
    """Constant voltages V1 = K1 v_ref / r, V2 = K2 v_ref / r of the *nominal* motors.

    In the model's steady state the motors carry no current, so phi_i' = V_i / K_i and
    v = r phi': with K1 = K2 = 1 this drives straight at ``v_ref``. When the true motor
    constants differ (the post's K2 = 0.99), the wheels turn at different rates and the
    robot drifts off the line on a circle, as the post showed (about 2.5 m in 10 s with
    its hub-force law). The observation is checked but not used.
    """

    name = "open_loop"

    def __init__(self, env: Any = None, **settings: Any) -> None:
        super().__init__(env, **settings)
        rates = np.full(2, self.settings.wheel_rate)
        self._action = self.to_action(self.feedforward_volts(rates))

    def act_rows(self, obs: np.ndarray) -> np.ndarray:
        return np.tile(self._action, (len(obs), 1))
