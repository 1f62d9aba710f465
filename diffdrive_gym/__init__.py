"""diffdrive-gym: the SymPy differential-drive robot as a Gymnasium environment.

>>> from diffdrive_gym import RobotParams, simulate
>>> traj = simulate((24.0, 24.0), 10.0, params=RobotParams(K2=0.99), hub_force="post")
>>> round(float(traj["y"][-1]), 2)
-2.44
"""

from diffdrive_gym.registration import ENV_ID, register
from diffdrive_gym.simulation.params import RobotParams
from diffdrive_gym.simulation.simulate import Trajectory, simulate

register()

__all__ = ["ENV_ID", "RobotParams", "Trajectory", "simulate"]
__version__ = "0.1.0"
