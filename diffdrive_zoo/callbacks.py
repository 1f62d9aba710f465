"""The SB3 callbacks of a training run (``diffdrive-zoo train-ppo``): evaluation and
checkpoints, every file written atomically and keyed by the step count, so a resumed run
evaluates and checkpoints where the uninterrupted one would have.

SB3's own ``EvalCallback`` and ``CheckpointCallback`` write straight to their final names
(a kill leaves a 0-byte checkpoint), save the best model without the statistics and
metadata an agent needs, and checkpoint in the middle of a rollout, which cannot be
resumed exactly. These keep SB3's evaluation and replace the saving.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import torch
from stable_baselines3.common.callbacks import BaseCallback, EvalCallback
from stable_baselines3.common.vec_env import VecEnv

from diffdrive_gym.cache import save_atomically
from diffdrive_zoo.checkpoints import Checkpoint, rotate, save_checkpoint, save_policy

BEST_DIR = "best"
BEST_MODEL = "best_model.zip"
EVALUATIONS_FILE = "evaluations.npz"


class RunEvalCallback(EvalCallback):
    """SB3's ``EvalCallback`` on the same seeded episodes every time, deterministic.

    Every ``eval_freq`` env.step() calls it evaluates ``n_eval_episodes`` episodes of
    ``eval_env`` (seeded with ``seed``), rewrites ``out/evaluations.npz`` atomically and,
    on a new best mean reward, writes ``out/best/best_model.zip`` with its
    ``best_model_vecnormalize.pkl`` and ``best_model.json`` (``metadata`` plus
    ``num_timesteps`` and ``mean_eval_reward``), so ``best/`` loads as an agent.
    :attr:`history` and :meth:`restore` carry its state across a resume.
    """

    def __init__(self, eval_env: VecEnv, out: Path, metadata: Mapping[str, Any], *,
                 n_eval_episodes: int, eval_freq: int, seed: int) -> None:
        super().__init__(eval_env, n_eval_episodes=n_eval_episodes, eval_freq=eval_freq,
                         log_path=str(out), best_model_save_path=None, deterministic=True,
                         verbose=0)
        self.evaluations_path = Path(out) / EVALUATIONS_FILE
        self.best_path = Path(out) / BEST_DIR / BEST_MODEL
        self.metadata = dict(metadata)
        self.seed = seed

    def _on_step(self) -> bool:
        if not (self.eval_freq > 0 and self.n_calls % self.eval_freq == 0):
            return True
        self.eval_env.seed(self.seed)
        best_before = self.best_mean_reward
        outcome: dict[str, bool] = {}

        def evaluate(tmp: Path) -> None:  # SB3 writes its np.savez to log_path
            self.log_path = str(tmp)
            outcome["continue"] = EvalCallback._on_step(self)

        save_atomically(evaluate, self.evaluations_path)
        if self.best_mean_reward > best_before:
            save_policy(self.model, self.best_path,
                        {**self.metadata, "mean_eval_reward": float(self.best_mean_reward)})
        return outcome["continue"]

    @property
    def history(self) -> dict[str, Any]:
        """The evaluations so far and the best mean reward (what a resume restores)."""
        return {"timesteps": list(self.evaluations_timesteps),
                "results": [list(r) for r in self.evaluations_results],
                "ep_lengths": [list(r) for r in self.evaluations_length],
                "successes": [list(r) for r in self.evaluations_successes],
                "best_mean_reward": float(self.best_mean_reward),
                "last_mean_reward": float(self.last_mean_reward)}

    def restore(self, history: Mapping[str, Any], num_timesteps: int, n_envs: int) -> None:
        """Continue after ``num_timesteps`` steps of ``n_envs`` envs with ``history``."""
        self.evaluations_timesteps = list(history["timesteps"])
        self.evaluations_results = [list(r) for r in history["results"]]
        self.evaluations_length = [list(r) for r in history["ep_lengths"]]
        self.evaluations_successes = [list(r) for r in history["successes"]]
        self.best_mean_reward = float(history["best_mean_reward"])
        self.last_mean_reward = float(history["last_mean_reward"])
        self.n_calls = num_timesteps // n_envs  # SB3 counts env.step() calls


class RunCheckpointCallback(BaseCallback):
    """A checkpoint (:func:`diffdrive_zoo.checkpoints.save_checkpoint`) at the first
    rollout start at or after every ``every`` env steps, and at the end: between two PPO
    updates, where the rollout buffer is empty, so nothing SB3 holds is lost. Keeps the
    newest ``keep``.
    """

    def __init__(self, directory: Path, every: int, keep: int,
                 metadata: Mapping[str, Any], evaluation: RunEvalCallback) -> None:
        super().__init__(verbose=0)
        self.directory = Path(directory)
        self.every = every
        self.keep = keep
        self.metadata = dict(metadata)
        self.evaluation = evaluation
        self.next_at = every

    def _init_callback(self) -> None:
        self.next_at = (self.model.num_timesteps // self.every + 1) * self.every

    def _on_rollout_start(self) -> None:
        if self.model.num_timesteps >= self.next_at:
            self.save()

    def _on_training_end(self) -> None:
        """The last update's state too, so --resume can extend a finished run."""
        if not Checkpoint(self.directory, self.model.num_timesteps).is_complete():
            self.save()

    def save(self) -> None:
        steps = self.model.num_timesteps
        save_checkpoint(self.model, Checkpoint(self.directory, steps), self.metadata,
                        self.evaluation.history)
        rotate(self.directory, self.keep)
        self.next_at = (steps // self.every + 1) * self.every

    def _on_step(self) -> bool:
        return True


class TorchThreadsCallback(BaseCallback):
    """Torch's intra-op threads by phase of PPO: ``rollout`` while it collects rollouts,
    where the env steps between the policy's forward passes on a few dozen observations
    and needs a core of its own, and ``update`` in its gradient updates, where the env is
    idle and the minibatches are large enough to split. Restores ``rollout`` at the end.
    """

    def __init__(self, rollout: int, update: int) -> None:
        super().__init__(verbose=0)
        for name, value in (("rollout", rollout), ("update", update)):
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ValueError(f"{name} threads must be an integer >= 1, got {value!r}")
        self.rollout = rollout
        self.update = update

    def _on_training_start(self) -> None:
        torch.set_num_threads(self.rollout)

    def _on_rollout_start(self) -> None:
        torch.set_num_threads(self.rollout)

    def _on_rollout_end(self) -> None:
        torch.set_num_threads(self.update)

    def _on_training_end(self) -> None:
        torch.set_num_threads(self.rollout)

    def _on_step(self) -> bool:
        return True
