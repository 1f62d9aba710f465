"""Run an agent on a set of seeded episodes at once: one vector env, one batched agent.

The evaluation programs (``evaluate.py``, ``robustness.py``) run every episode of their
fixed sets this way. Episode j of a batch is the single env's episode from
``env.reset(seed=seeds[j], options=options[j])`` step for step (the vector env's
contract), and the agent acts on the batch with its memory per row, as one agent per
episode would (``agents.base.Agent``), so the results are those of running the episodes
one by one, at a fraction of the cost.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np


@dataclasses.dataclass
class Rollout:
    """One episode of a batch; per step the reset's values first, then one per step.

    Attributes:
        pose: (T + 1, 3) x m, y m, theta rad.
        cross_track_error: (T + 1,) m.
        speed: (T + 1,) m/s.
        progress: (T + 1,) m along the reference.
        actions: (T, 2) the agent's actions as it returned them.
        rewards: (T,).
        terminated: whether the episode ended by termination (not only the time limit).
        reference: (m, 2) m, the samples of the episode's path (None on the line task).
    """

    pose: np.ndarray
    cross_track_error: np.ndarray
    speed: np.ndarray
    progress: np.ndarray
    actions: np.ndarray
    rewards: np.ndarray
    terminated: bool
    reference: np.ndarray | None


INFO_KEYS = ("pose", "cross_track_error", "speed", "progress")


def rollouts(env_id: str, agent: Any, starts: Sequence[tuple[dict | None, int]],
             **env_kwargs: Any) -> list[Rollout]:
    """Every episode of ``starts`` ((reset options or None, reset seed) each), run together
    by ``agent`` in ``gym.make_vec(env_id, len(starts), **env_kwargs)`` (e.g.
    ``max_episode_steps``, task settings); one :class:`Rollout` per start, in order."""
    n = len(starts)
    if n == 0:
        return []
    venv = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point",
                        **env_kwargs)
    inner = venv.unwrapped
    obs, info = venv.reset(seed=[seed for _, seed in starts],
                           options=[dict(options or {}) for options, _ in starts])
    references = [_reference(inner, j) for j in range(n)]
    agent.reset()
    steps = {key: [np.array(info[key])] for key in INFO_KEYS}  # (n, ...) per step
    actions: list[np.ndarray] = []
    rewards: list[np.ndarray] = []
    length = np.zeros(n, dtype=np.int64)  # steps of each episode, once it has ended
    terminated = np.zeros(n, dtype=bool)
    running = np.ones(n, dtype=bool)
    while running.any():
        action = agent.act(obs)
        obs, reward, term, trunc, info = venv.step(action)
        for key in INFO_KEYS:
            steps[key].append(np.array(info[key]))
        actions.append(action)
        rewards.append(reward)
        ended = running & (term | trunc)
        length[ended] = len(actions)
        terminated[ended] = term[ended]
        running &= ~ended
        agent.reset(ended)  # these envs restart at the next step (not recorded)
    venv.close()
    per_step = {key: np.stack(values, axis=1) for key, values in steps.items()}
    actions_, rewards_ = np.stack(actions, axis=1), np.stack(rewards, axis=1)
    return [Rollout(*(per_step[key][j, :length[j] + 1] for key in INFO_KEYS),
                    actions_[j, :length[j]], rewards_[j, :length[j]], bool(terminated[j]),
                    references[j]) for j in range(n)]


def _reference(inner: Any, j: int) -> np.ndarray | None:
    """(m, 2) m, the samples of env j's current path, or None (the line task)."""
    return reference_of(inner.task, inner.batch.geometry[j])


def reference_of(task: Any, geometry: np.ndarray) -> np.ndarray | None:
    """(m, 2) m, the samples of the path a robot with this geometry row follows (the
    task's drawn :class:`~diffdrive_gym.engine.shapes.Polyline`), or None (the line)."""
    from diffdrive_gym.engine.shapes import Polyline

    lines = [shape for shape in task.shapes(geometry) if isinstance(shape, Polyline)]
    return np.array(lines[0].points) if lines else None
