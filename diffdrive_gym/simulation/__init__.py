"""The robot itself: its equations of motion derived with sympy, compiled once into numba
kernels, and integrated with fixed-step RK4.

- :mod:`~diffdrive_gym.simulation.layout`: the order and names of states, inputs, parameters;
- :mod:`~diffdrive_gym.simulation.params`: :class:`RobotParams`, the robot's physical parameters;
- :mod:`~diffdrive_gym.simulation.model`: the derivation (the only sympy user at run time);
- :mod:`~diffdrive_gym.simulation.model_source`: the derived kernel source of the model,
  cached on disk and shipped with the package (no sympy when it matches);
- :mod:`~diffdrive_gym.simulation.codegen`: sympy -> code (numba kernels, C), cached on disk;
- :mod:`~diffdrive_gym.simulation.core`: batched RK4 and the stable substep count;
- :mod:`~diffdrive_gym.simulation.simulate`: open-loop simulation of one robot;
- :mod:`~diffdrive_gym.simulation.linearize`: the model linearised about straight driving.
"""
