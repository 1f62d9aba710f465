"""The names that only a task's compiled module defines: the boundary between the
engine's hand-written step (:mod:`diffdrive_gym.engine.step`) and what
:mod:`diffdrive_gym.engine.assemble` generates from the task's declarations.

The step imports these so that its source reads (and lints) as ordinary Python; only
function bodies are copied into the generated module, where these names are the task's
own. Calling one outside a compiled module raises.
"""

N_MEMORY = 0
"""The engine's memory slots plus the task's; the action-delay queue starts here."""
N_QUANTITIES = 0
"""Length of the task's quantities row."""
STATUS_NON_FINITE = 0
"""The status of a robot whose state stopped being finite: 1 + the task's termination terms."""


def _generated_only(name: str) -> RuntimeError:
    return RuntimeError(
        f"{name} exists only in a task's compiled module (diffdrive_gym.engine.assemble)")


def task_measure(s, p, settings, geometry, memory, quantities):
    """Fill the task's quantities from the true state (its geometry's measure kernel)."""
    raise _generated_only("task_measure")


def task_derive(s, p, quantities):
    """Fill the quantities computed from the state alone (true or measured)."""
    raise _generated_only("task_derive")


def task_remember(s, p, settings, quantities, memory):
    """Update the task's memory from the measured quantities after a step."""
    raise _generated_only("task_remember")


def task_quantity_noise(settings, quantities, noise, j):
    """Add Gaussian noise to the measured quantities (their observation_noise)."""
    raise _generated_only("task_quantity_noise")


def observe_robot(s, p, settings, quantities, memory, action, term_settings, obs):
    """Fill one observation row from the task's observation terms."""
    raise _generated_only("observe_robot")


def status_robot(s, p, settings, quantities, memory, action, term_settings):
    """0, or the number (from 1) of the first termination term that fires."""
    raise _generated_only("status_robot")


def reward_robot(s, p, settings, quantities, memory, action, term_settings, status, terms):
    """The reward from the task's reward terms (a bonus reads ``status``); their values go
    to ``terms``."""
    raise _generated_only("reward_robot")
