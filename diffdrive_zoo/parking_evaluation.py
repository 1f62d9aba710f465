"""Evaluate agents on one fixed, seeded set of parking episodes (``evaluate.py --task parking``).

    python scripts/evaluate.py --task parking --out outputs/eval_parking
    python scripts/evaluate.py --task parking --ppo-model runs/parking/model.zip --episodes 8

The set (:func:`parking_evaluation_set`): ``--episodes`` goals (default 32) drawn from a
fixed seed as the task draws its own (its ``goal_distance_range`` away in a uniform
direction, any heading), the start heading uniform in +-``start_heading`` and K1, K2
uniform in the task's ``motor_constant_range``, each given to ``reset`` as options, so
every agent and both parking ids see the same episodes. The agents run on
``DiffDriveParkingFlat-v0`` (the shipped learned policy's id; move_to_pose reads either
observation).

Per agent (:func:`summarise`): the success rate (the task's own test: within its position
and heading tolerances, below its speed and yaw-rate tolerances), the median time to
park over the successful episodes (s), the median final position error (m) and final
heading error (deg), the median path length (m, the wheel-base centre's), the mean
action roughness (mean |a_t - a_{t-1}| over the whole episode, both actions, per control
step) and the time-to-park ratio to the first agent's. Writes results_parking.md / .json
and plots: the paths to the first goals and the distance and heading errors over time.
"""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import diffdrive_gym  # noqa: F401  (registers the ids)
from agents import make_agent
from diffdrive_gym.cache import save_figure, write_atomically

PARKING_ENV_ID = "DiffDriveParkingFlat-v0"
"""The id the parking evaluation runs every agent on."""
DEFAULT_AGENTS: tuple[str, ...] = ("move_to_pose", "ppo")
"""The agents ``--task parking`` evaluates by default: the classical one first (the
ratios are to it), then the shipped learned policy."""
EVALUATION_SEED = 2026
DEFAULT_EPISODES = 32
PLOTTED_GOALS = 6
"""How many of the set's goals the path plot shows."""


@dataclasses.dataclass
class ParkingEpisode:
    """One agent's run of one parking episode; arrays per control step (the first row is
    the reset's)."""

    goal: np.ndarray  # (3,) x m, y m, theta rad
    t: np.ndarray  # s
    pose: np.ndarray  # (n, 3) x, y, theta
    distance_to_goal: np.ndarray  # m
    heading_error: np.ndarray  # rad
    actions: np.ndarray  # (n - 1, 2) in [-1, 1]
    success: bool

    def metrics(self) -> dict[str, float]:
        steps = np.diff(self.actions, axis=0)
        return {
            "success": float(self.success),
            "time_to_park_s": float(self.t[-1]) if self.success else math.nan,
            "final_position_error_m": float(self.distance_to_goal[-1]),
            "final_heading_error_deg": math.degrees(abs(float(self.heading_error[-1]))),
            "path_length_m": float(np.sum(np.hypot(*np.diff(self.pose[:, :2], axis=0).T))),
            "roughness": float(np.mean(np.abs(steps))) if len(steps) else 0.0,
        }


def parking_evaluation_set(env: gym.Env, n_episodes: int = DEFAULT_EPISODES,
                           seed: int = EVALUATION_SEED) -> list[dict[str, Any]]:
    """Reset options (goal, initial_pose, motor_constants) of every episode, drawn from
    ``seed`` with the ranges ``env``'s task declares."""
    task = env.unwrapped.task
    rng = np.random.default_rng(seed)
    episodes = []
    for _ in range(n_episodes):
        distance = rng.uniform(*task.goal_distance_range)
        bearing, goal_heading = rng.uniform(-math.pi, math.pi, size=2)
        heading = rng.uniform(-task.start_heading, task.start_heading)
        k1, k2 = rng.uniform(*task.motor_constant_range, size=2)
        episodes.append({"goal": (distance * math.cos(bearing), distance * math.sin(bearing),
                                  goal_heading),
                         "initial_pose": (0.0, 0.0, heading),
                         "motor_constants": (k1, k2)})
    return episodes


def run_parking_episode(env: gym.Env, agent: Any, options: dict[str, Any],
                        seed: int = 0) -> ParkingEpisode:
    """One episode of ``agent`` from ``env.reset(seed=seed, options=options)``."""
    obs, info = env.reset(seed=seed, options=options)
    agent.reset()
    poses, distances, headings, actions = ([info["pose"]], [info["distance_to_goal"]],
                                           [info["heading_error"]], [])
    terminated = truncated = False
    while not (terminated or truncated):
        action = agent.act(obs)
        obs, _, terminated, truncated, info = env.step(action)
        poses.append(info["pose"])
        distances.append(info["distance_to_goal"])
        headings.append(info["heading_error"])
        actions.append(np.clip(action, -1, 1))
    dt = env.unwrapped.task.control_dt
    return ParkingEpisode(np.asarray(options["goal"], dtype=float), dt * np.arange(len(poses)),
                          np.array(poses), np.array(distances), np.array(headings),
                          np.array(actions), bool(info["is_success"]))


def summarise(runs: list[ParkingEpisode]) -> dict[str, float]:
    """Success rate, medians over the episodes (time to park: over the successful
    ones; NaN if none), mean roughness."""
    table = [run.metrics() for run in runs]

    def column(key: str) -> np.ndarray:
        return np.array([row[key] for row in table])

    times = column("time_to_park_s")
    return {
        "episodes": len(runs),
        "success_rate": float(np.mean(column("success"))),
        "median_time_to_park_s": float(np.median(times[np.isfinite(times)]))
        if np.isfinite(times).any() else math.nan,
        "median_final_position_error_m": float(np.median(column("final_position_error_m"))),
        "median_final_heading_error_deg": float(np.median(column("final_heading_error_deg"))),
        "median_path_length_m": float(np.median(column("path_length_m"))),
        "mean_roughness": float(np.mean(column("roughness"))),
    }


def evaluate_parking(agent_names: list[str], agent_kwargs: dict[str, dict], n_episodes: int,
                     env_id: str = PARKING_ENV_ID, seed: int = EVALUATION_SEED
                     ) -> tuple[dict[str, list[ParkingEpisode]], dict[str, dict[str, float]]]:
    """Every agent on the same set; (episodes per agent, summary per agent), the summary
    with each agent's time-to-park ratio to the first agent's."""
    env = gym.make(env_id)
    cases = parking_evaluation_set(env, n_episodes, seed)
    episodes, summary = {}, {}
    for name in agent_names:
        agent = make_agent(name, env=env, **agent_kwargs.get(name, {}))
        episodes[name] = [run_parking_episode(env, agent, options) for options in cases]
        summary[name] = summarise(episodes[name])
    reference = summary[agent_names[0]]["median_time_to_park_s"]
    for table in summary.values():
        table["time_to_park_ratio"] = table["median_time_to_park_s"] / reference
    env.close()
    return episodes, summary


PARKING_COLUMNS = [
    ("success", "success_rate", 100.0, "{:.0f} %"),
    ("median time to park (s)", "median_time_to_park_s", 1.0, "{:.2f}"),
    ("time ratio", "time_to_park_ratio", 1.0, "{:.2f}"),
    ("final position error (cm)", "median_final_position_error_m", 100.0, "{:.2f}"),
    ("final heading error (deg)", "median_final_heading_error_deg", 1.0, "{:.2f}"),
    ("path length (m)", "median_path_length_m", 1.0, "{:.2f}"),
    ("roughness", "mean_roughness", 1.0, "{:.4f}"),
]
"""(header, summary key, scale, format) of the table's columns."""


def plot_parking(episodes: dict[str, list[ParkingEpisode]], out: Path) -> list[Path]:
    """The paths to the first goals (goals drawn as arrows) and the distance and heading
    errors over time of every episode; the files written."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    written = []
    first = next(iter(episodes.values()))
    n = min(PLOTTED_GOALS, len(first))
    columns = min(3, n)
    rows = math.ceil(n / columns)
    fig, axes = plt.subplots(rows, columns, figsize=(4 * columns, 4 * rows), squeeze=False)
    for k, ax in enumerate(axes.flat):
        if k >= n:
            ax.set_visible(False)
            continue
        for name, runs in episodes.items():
            run = runs[k]
            ax.plot(run.pose[:, 0], run.pose[:, 1], label=f"{name} ({run.t[-1]:.1f} s"
                    f"{'' if run.success else ', failed'})")
        goal = first[k].goal
        ax.quiver(goal[0], goal[1], math.cos(goal[2]), math.sin(goal[2]), color="k",
                  scale=8, width=0.01, label="goal")
        ax.plot(0.0, 0.0, "ko", markersize=4)
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_title(f"goal {k}", fontsize=9)
        ax.legend(fontsize=7)
    fig.tight_layout()
    written.append(out / "parking_paths.png")
    save_figure(fig, written[-1])

    fig, (top, bottom) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for color, (name, runs) in zip(plt.rcParams["axes.prop_cycle"].by_key()["color"],
                                   episodes.items(), strict=False):
        for j, run in enumerate(runs):
            label = name if j == 0 else None
            top.plot(run.t, run.distance_to_goal, color=color, alpha=0.4, label=label)
            bottom.plot(run.t, np.degrees(np.abs(run.heading_error)), color=color,
                        alpha=0.4, label=label)
    top.set_yscale("log")
    top.set_ylabel("distance to goal (m)")
    bottom.set_yscale("log")
    bottom.set_ylabel("|heading error| (deg)")
    bottom.set_xlabel("t (s)")
    top.legend(fontsize=8)
    fig.tight_layout()
    written.append(out / "parking_errors.png")
    save_figure(fig, written[-1])
    return written


def main_parking(agent_names: list[str], agent_kwargs: dict[str, dict], n_episodes: int,
                 out: Path, plots: bool = True) -> int:
    """``--task parking``: evaluate, print and write the table, the JSON and the plots."""
    from diffdrive_zoo.evaluate import markdown_table

    episodes, summary = evaluate_parking(agent_names, agent_kwargs, n_episodes)
    table = markdown_table(summary, PARKING_COLUMNS)
    print(table)
    write_atomically(out / "results_parking.md", table + "\n")
    write_atomically(out / "results_parking.json", json.dumps(summary, indent=2))
    if plots:
        for path in plot_parking(episodes, out):
            print(f"wrote {path}")
    return 0
