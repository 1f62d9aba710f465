"""The names that only the generated kernel module defines: the one boundary between the
hand-written kernels and :mod:`diffdrive_gym.simulation.codegen`'s output.

Kernels import ``rhs``, ``constants`` and ``N_CONSTANTS`` from here so that their source
reads (and lints) as ordinary Python. Only the function bodies are copied into the
generated module, where these names are the model's own: ``constants(p, c)`` fills the
(N_CONSTANTS,) vector of a robot's parameter-only subexpressions, ``rhs(s, v, c, out)``
writes the state derivative (9,). To run a kernel as plain Python, take it from
``codegen.plain_kernels(...)``, not from its defining module.
"""

N_CONSTANTS = 0
"""Length of the ``constants`` vector; the generated module defines the real one."""


def _generated_only(name: str) -> RuntimeError:
    return RuntimeError(
        f"{name} exists only in the generated kernel module; call the kernel from "
        "codegen.load_kernels(...) (compiled) or codegen.plain_kernels(...) (plain Python)"
    )


def constants(p, c):
    """Fill c with the parameter-only subexpressions of the model for parameters p (11,)."""
    raise _generated_only("constants")


def rhs(s, v, c, out):
    """Write the derivative of state s (9,) under volts v (2,) and constants c into out."""
    raise _generated_only("rhs")


# Per task (envs/assemble.py): the step's task-specific parts, generated from its terms.

STATUS_NON_FINITE = 0
"""The status of a robot whose state stopped being finite: 1 + the task's termination terms."""


def reference_errors(s, p, geometry, memory, errors):
    """Fill the ERR_* slots of errors from the task's reference (e.g. tasks/line/reference.py)."""
    raise _generated_only("reference_errors")


def observe_robot(s, p, settings, errors, memory, action, q, obs):
    """Fill one observation row from the task's observation terms."""
    raise _generated_only("observe_robot")


def reward_robot(s, p, settings, errors, memory, action, q, terms):
    """The reward from the task's reward terms; their values go to terms."""
    raise _generated_only("reward_robot")


def status_robot(s, p, settings, errors, memory, action, q):
    """0, or the number (from 1) of the first termination term that fires."""
    raise _generated_only("status_robot")
