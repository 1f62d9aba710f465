"""A controller's memory of its own recent commands, as extra policy inputs.

Under actuation latency the action that moves the robot now was commanded one or more
steps ago, so the measured state alone no longer determines what happens next: the
commands still in flight do. The observation already reports the last command
(``previous_action_1/2``); a policy with a command history of length L also sees the L
commands before it. With a delay of at most L + 1 steps every command still in flight
is then in the policy's input, and the currents (which follow the applied voltage within
a few milliseconds) tell which of them is being applied.

The history belongs to the controller, not to the env: the registered envs' observations
stay as they are, and whoever runs the policy keeps the history (the SB3 wrapper
:class:`diffdrive_gym.integrations.sb3.CommandHistory` in training,
:class:`agents.ppo.PPOAgent`, the exported C controller's state). One layout everywhere: the
policy's input is the
observation followed by ``older`` = (a_{t-2}, ..., a_{t-1-L}), newest first, each action
(motor 1, motor 2) clipped to [-1, 1] as the env applies it, zeros before an episode's
first commands.
"""

from __future__ import annotations

import numpy as np

from diffdrive_gym.validation import positive_integer

MAX_LENGTH = 8
"""The longest history accepted (8 older commands: 0.4 s at the default 0.05 s step)."""


def check_length(name: str, value: object) -> int:
    """``value`` as a history length in [1, MAX_LENGTH], else ValueError naming ``name``."""
    length = positive_integer(name, value)
    if length > MAX_LENGTH:
        raise ValueError(f"{name} must be an integer in [1, {MAX_LENGTH}], got {value!r}")
    return length


class CommandBuffer:
    """The last ``length + 1`` commanded actions of ``n`` controllers.

    Args:
        n: number of controllers (robots).
        length: L, the number of commands before the last one that ``older`` returns.
    """

    def __init__(self, n: int, length: int) -> None:
        self.n = positive_integer("n", n)
        self.length = check_length("length", length)
        self._commands = np.zeros((self.n, self.length + 1, 2), dtype=np.float32)

    def push(self, actions: np.ndarray) -> None:
        """Record the actions (n, 2) just commanded (clipped to [-1, 1], as applied)."""
        actions = np.asarray(actions, dtype=np.float32).reshape(self.n, 2)
        self._commands[:, 1:] = self._commands[:, :-1]
        self._commands[:, 0] = np.clip(actions, -1.0, 1.0)

    def clear(self, rows: np.ndarray | None = None) -> None:
        """Forget the commands of ``rows`` (a boolean mask or indices; all if None), as at
        the start of an episode."""
        if rows is None:
            self._commands[:] = 0.0
        else:
            self._commands[rows] = 0.0

    def older(self) -> np.ndarray:
        """float32 (n, 2 L): a_{t-2}, ..., a_{t-1-L}, newest first, motor 1 then motor 2."""
        return self._commands[:, 1:].reshape(self.n, 2 * self.length).copy()

    def extend(self, obs: np.ndarray) -> np.ndarray:
        """The policy input: ``obs`` (n, n_obs) followed by :meth:`older`, float32."""
        obs = np.asarray(obs, dtype=np.float32).reshape(self.n, -1)
        return np.concatenate([obs, self.older()], axis=1)
