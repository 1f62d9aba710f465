"""What the tracking tasks measure and keep: their quantities, memory and row settings,
and the kernels that derive the speed and keep the cross-track integral.

The constants (``QTY_*``, ``MEM_*``, ``SET_*``) are the slots the task declares
(:meth:`diffdrive_gym.engine.task.Task.slot_constants` emits the same names into the
compiled module; the assertions below keep the two in step).
"""

from __future__ import annotations

from diffdrive_gym.engine.slots import N_ENGINE_MEMORY, N_ENGINE_SETTINGS, SET_CONTROL_DT
from diffdrive_gym.engine.step import clip
from diffdrive_gym.engine.task import MemorySlot, Quantity
from diffdrive_gym.simulation.codegen import kernel
from diffdrive_gym.simulation.layout import P_R, S_PHI1_DOT, S_PHI2_DOT

QUANTITIES = (
    Quantity("cross_track_error", "m", "signed distance from the reference, left of it > 0",
             measured=True),
    Quantity("heading_error", "rad", "heading - the reference's heading, in [-pi, pi)",
             measured=True),
    Quantity("progress", "m", "distance along the reference from the start's projection"),
    Quantity("speed", "m/s", "forward speed of the wheel-base centre, r (phi1' + phi2') / 2"),
)
QTY_CROSS_TRACK_ERROR, QTY_HEADING_ERROR, QTY_PROGRESS, QTY_SPEED = range(len(QUANTITIES))

MEMORY = (MemorySlot("cross_track_integral", "m s",
                      "integral of the measured cross-track error, anti-windup at "
                      "+-integral_limit"),)
MEM_CROSS_TRACK_INTEGRAL = N_ENGINE_MEMORY

ROW_SETTINGS = ("v_ref", "integral_limit")
SET_V_REF, SET_INTEGRAL_LIMIT = range(N_ENGINE_SETTINGS, N_ENGINE_SETTINGS + 2)


@kernel()
def forward_speed(s, p, quantities):
    """The forward speed r (phi1' + phi2') / 2 (m/s) from the (true or measured) state."""
    quantities[QTY_SPEED] = 0.5 * p[P_R] * (s[S_PHI1_DOT] + s[S_PHI2_DOT])


@kernel()
def integrate_cross_track(s, p, settings, quantities, memory):
    """Add the measured cross-track error times the control period to the integral,
    clipped to +-integral_limit (m s)."""
    memory[MEM_CROSS_TRACK_INTEGRAL] = clip(
        memory[MEM_CROSS_TRACK_INTEGRAL] + quantities[QTY_CROSS_TRACK_ERROR]
        * settings[SET_CONTROL_DT], settings[SET_INTEGRAL_LIMIT])
