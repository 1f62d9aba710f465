"""diffdrive-zoo: the programs around the envs and agents, shipped with the package.

As RL Baselines3 Zoo is to SB3: training from committed hyperparameters
(``hyperparams/ppo.yml``, package data; resumable), evaluation, robustness tables, the
comparison of a retrained policy with the shipped one, export, the post's figures, RLlib
training and Tune sweeps. Each is a module with a ``main(argv)``;
run them as ``diffdrive-zoo <program> ...`` (console script), ``python -m
diffdrive_zoo.<module> ...``, or ``python scripts/<module>.py ...`` in the repository.
Importing this package imports nothing heavy.
"""

PROGRAMS: dict[str, str] = {
    "train-ppo": "diffdrive_zoo.train_ppo",
    "evaluate": "diffdrive_zoo.evaluate",
    "robustness": "diffdrive_zoo.robustness",
    "compare": "diffdrive_zoo.compare",
    "export": "diffdrive_zoo.export",
    "reproduce-post": "diffdrive_zoo.reproduce_post",
    "train-rllib": "diffdrive_zoo.train_rllib",
    "tune-rllib": "diffdrive_zoo.tune_rllib",
    "results": "diffdrive_zoo.results",
    "web": "diffdrive_zoo.web",
}
"""``diffdrive-zoo <name>`` -> the module whose ``main(argv)`` runs it."""
