"""Glue for the RL libraries that take more than a Gymnasium env.

- :mod:`~diffdrive_gym.integrations.sb3`: the native vector env as an SB3 ``VecEnv``,
  and the :class:`~diffdrive_gym.integrations.sb3.CommandHistory` wrapper;
- :mod:`~diffdrive_gym.integrations.command_history`: a controller's memory of its commands;
- :mod:`~diffdrive_gym.integrations.rllib`: RLlib env routes, env_config checks, a PPO config.
"""
