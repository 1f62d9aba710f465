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
