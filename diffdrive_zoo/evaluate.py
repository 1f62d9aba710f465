"""Evaluate every agent on one fixed, seeded set of episodes of the line or the path task.

    python scripts/evaluate.py --out outputs/eval                       # shipped PPO policy
    python scripts/evaluate.py --ppo-model runs/ppo/model.zip --out outputs/eval
    python scripts/evaluate.py --agents pid lqr --video --out outputs/eval
    python scripts/evaluate.py --task path --out outputs/eval_path      # DiffDrivePath-v0
    python scripts/evaluate.py --rllib-checkpoint runs/rllib/checkpoint --out outputs/eval
                                        # + the RLlib policy (needs ray: the rllib venv)
    python scripts/evaluate.py --task robustness --video --out outputs/robustness
                                        # DiffDriveLine-v1 under the seven conditions
    python scripts/evaluate.py --html --out outputs/eval   # + OUT/replay/index.html

Line task (``--task line``, DiffDriveLine-v0, ``evaluation_set``): the post's case
(K2 = 0.99, starting on the line) and episodes with K1, K2 uniform in (0.9, 1.1), beyond
the training range (0.95, 1.05), start offsets in +-0.5 m and headings in +-0.3 rad, drawn
from a fixed seed. Prints a table per agent and writes results.json, results.md and plots
(paths in the post's case, cross-track error over time, a summary bar chart) to --out;
--video records the post's case per agent; --html writes every episode of the set as one
offline replay page, OUT/replay/index.html (``diffdrive_gym.render.replay``: the agents side
by side on each episode, with a time slider and play speed).

Path task (``--task path``, DiffDrivePath-v0, ``path_evaluation_set``): a circle
(R = 5 m), a figure-eight and a sine lane, each with K2 = 0.99 and with K1, K2 drawn in
(0.9, 1.1), and ``--episodes`` random paths (the env's own, from fixed seeds) with K1, K2
in (0.9, 1.1); start offsets and headings drawn by the env from the episode's seed; 20 s
episodes. The same table with progress along the path for distance, plus the steady RMS
error on the circle; plots: every agent's path over the figure-eight (with the reference),
cross-track error over time (figure-eight and circle). Then the shape check
(``path_shape_set``, results_path_shapes.md / .json): a 6 m circle and an S-bend (two
90 degree bends of radius 6 m), each from ``--shape-episodes`` (8) starts drawn by the env
(K2 = 0.99, then K1, K2 drawn in (0.9, 1.1)) and once from rest on the path with
K2 = 0.99: mean |e| per shape and start. Both main tables carry the action
roughness: the mean over the second half of each episode of |a_t - a_{t-1}| (mean of the
two actions, per 0.05 s step; actions in [-1, 1]).

Parking (``--task parking``, DiffDriveParkingFlat-v0): move_to_pose and the shipped
learned policy on a seeded set of goals; success rate, time to park, final errors, path
length, roughness and plots (:mod:`diffdrive_zoo.parking_evaluation`).

Robustness (``--task robustness``, DiffDriveLine-v1): ``scripts/robustness.py``'s table of
every agent under nominal conditions, observation noise, one and two steps of latency, a
heavier robot, K in (0.8, 1.2) and 60 s episodes (``--episodes`` seeded episodes, default
8, + the post's case), its plots, and with --video its GIF of PPO beside open loop.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import diffdrive_gym
from agents import AGENT_NAMES, OPTIONAL_AGENTS, PARKING_AGENTS, make_agent
from diffdrive_gym.cache import save_figure, write_atomically
from diffdrive_zoo import parking_evaluation
from diffdrive_zoo.robustness import AGENTS as ROBUSTNESS_AGENTS
from diffdrive_zoo.robustness import EPISODES as ROBUSTNESS_EPISODES
from diffdrive_zoo.robustness import main as robustness_main
from diffdrive_zoo.rollout import reference_of, rollouts

EVALUATION_SEED = 2026
POST_CASE = {"motor_constants": (1.0, 0.99), "initial_pose": (0.0, 0.0, 0.0)}
PATH_ENV_ID = "DiffDrivePath-v0"


@dataclasses.dataclass
class Episode:
    """One agent's run of one evaluation episode; arrays are per control step."""

    name: str
    t: np.ndarray  # s
    pose: np.ndarray  # (n, 3) x, y, theta
    cross_track_error: np.ndarray  # m
    speed: np.ndarray  # m/s
    actions: np.ndarray  # (n, 2)
    rewards: np.ndarray
    terminated: bool
    progress: np.ndarray | None = None  # m along the reference (info["progress"])
    reference: np.ndarray | None = None  # (m, 2) the path's samples (path task)

    def metrics(self, v_ref: float, line_heading: float = 0.0) -> dict[str, float]:
        half = len(self.t) // 2
        direction = np.array([np.cos(line_heading), np.sin(line_heading)])
        return {
            "mean_abs_cte_m": float(np.mean(np.abs(self.cross_track_error))),
            "ss_rms_cte_m": float(np.sqrt(np.mean(self.cross_track_error[half:] ** 2))),
            "mean_speed_error_mps": float(np.mean(np.abs(self.speed - v_ref))),
            "distance_m": float((self.pose[-1, :2] - self.pose[0, :2]) @ direction),
            "effort": float(np.mean(0.5 * np.sum(self.actions**2, axis=1))),
            "roughness": self.roughness(),
            "return": float(np.sum(self.rewards)),
            "terminated": float(self.terminated),
        }

    def roughness(self) -> float:
        """Mean |a_t - a_{t-1}| over the second half of the episode (both actions, per
        control step; the actions are fractions of v_max)."""
        half = len(self.actions) // 2
        steps = np.diff(self.actions[max(half - 1, 0):], axis=0)
        return float(np.mean(np.abs(steps))) if len(steps) else 0.0


def evaluation_set(n_random: int = 24, seed: int = EVALUATION_SEED) -> list[tuple[str, dict]]:
    """(name, reset options) of every evaluation episode: the post's case first."""
    rng = np.random.default_rng(seed)
    episodes = [("post K2=0.99", POST_CASE)]
    for k in range(n_random):
        k1, k2 = rng.uniform(0.9, 1.1, size=2)
        offset, heading = rng.uniform(-0.5, 0.5), rng.uniform(-0.3, 0.3)
        episodes.append((f"random {k}", {"motor_constants": (k1, k2),
                                         "initial_pose": (0.0, offset, heading)}))
    return episodes


def run_episodes(env_id: str, agent: Any, episodes: list[tuple[str, dict | None, int]],
                 **env_kwargs: Any) -> list[Episode]:
    """Every (name, reset options, reset seed) episode of ``agent`` on ``env_id``, all at
    once (:func:`diffdrive_zoo.rollout.rollouts`: the same episodes as
    :func:`run_episode` one by one)."""
    runs = rollouts(env_id, agent, [(options, seed) for _, options, seed in episodes],
                    **env_kwargs)
    dt = agent.settings.control_dt
    return [Episode(name, dt * np.arange(len(run.pose)), run.pose, run.cross_track_error,
                    run.speed, np.clip(run.actions, -1, 1), run.rewards, run.terminated,
                    run.progress, run.reference)
            for (name, _, _), run in zip(episodes, runs, strict=True)]


def run_episode(env: gym.Env, agent: Any, name: str, options: dict, seed: int = 0) -> Episode:
    """One episode of ``agent`` from ``env.reset(seed=seed, options=options)``."""
    obs, info = env.reset(seed=seed, options=options)
    agent.reset()
    poses, errors, speeds, actions, rewards = [info["pose"]], [info["cross_track_error"]], \
        [info["speed"]], [], []
    progress = [info["progress"]]
    reference = reference_points(env)
    terminated = truncated = False
    while not (terminated or truncated):
        action = agent.act(obs)
        obs, reward, terminated, truncated, info = env.step(action)
        poses.append(info["pose"])
        errors.append(info["cross_track_error"])
        speeds.append(info["speed"])
        progress.append(info["progress"])
        actions.append(np.clip(action, -1, 1))
        rewards.append(reward)
    dt = env.unwrapped.task.control_dt
    return Episode(name, dt * np.arange(len(poses)), np.array(poses), np.array(errors),
                   np.array(speeds), np.array(actions), np.array(rewards), bool(terminated),
                   np.array(progress), reference)


def reference_points(env: gym.Env) -> np.ndarray | None:
    """(m, 2) m, the samples of the current episode's path, or None (the line task)."""
    inner = env.unwrapped
    return reference_of(inner.task, inner.batch.geometry[0])


def evaluate_agent(env: gym.Env, agent: Any, n_random: int, records: list | None = None
                   ) -> tuple[list[Episode], dict[str, float]]:
    """One agent on :func:`evaluation_set` in ``env`` (DiffDriveLine-v0): its episodes
    and its table row (means over episodes unless named otherwise); with ``records`` (a
    list), each episode is recorded there too (``diffdrive_gym.render.replay``)."""
    v_ref = env.unwrapped.task.v_ref
    start = time.perf_counter()
    runs = run_cases(recorded(env, agent.name, records), agent, evaluation_set(n_random),
                     records)
    elapsed = time.perf_counter() - start
    per_episode = [run.metrics(v_ref) for run in runs]
    table = {key: float(np.mean([m[key] for m in per_episode])) for key in per_episode[0]}
    table["terminations"] = int(sum(m["terminated"] for m in per_episode))
    del table["terminated"]
    table["max_ss_rms_cte_m"] = float(max(m["ss_rms_cte_m"] for m in per_episode))
    table["post_case_ss_rms_cte_m"] = per_episode[0]["ss_rms_cte_m"]
    table["post_case_final_y_m"] = float(runs[0].pose[-1, 1])
    table["episodes"] = len(runs)
    table["eval_wall_s"] = elapsed
    return runs, table


def recorded(env: gym.Env, name: str, records: list | None) -> gym.Env:
    """``env``, wrapped in a recorder for the replay page if ``records`` is a list."""
    if records is None:
        return env
    from diffdrive_gym.render.replay import RecordEpisodes

    return RecordEpisodes(env, label=name)


def run_cases(env: gym.Env, agent: Any, cases: list[tuple], records: list | None
              ) -> list[Episode]:
    """``run_episode`` for each (name, options[, seed]) case: without ``records`` all at
    once (:func:`run_episodes` on ``env``'s id: the same episodes); with ``records``
    (``env`` a :class:`~diffdrive_gym.render.replay.RecordEpisodes`) one by one in
    ``env``, each episode's record appended there (its case named as the episode)."""
    if records is None:
        return run_episodes(env.spec.id, agent, [(name, options, *(seed or [0]))
                                                 for name, options, *seed in cases],
                            max_episode_steps=env.spec.max_episode_steps, **env.spec.kwargs)
    runs = []
    for name, options, *seed in cases:
        if records is not None:
            env.case = name
        runs.append(run_episode(env, agent, name, options, *seed))
    if records is not None:
        records.extend(env.episodes)
    return runs


def evaluate(agent_names: list[str], agent_kwargs: dict[str, dict], n_random: int,
             records: list | None = None
             ) -> tuple[dict[str, list[Episode]], dict[str, dict[str, float]]]:
    """Every agent on :func:`evaluation_set`; with ``records`` (a list), each episode is
    also recorded there (``diffdrive_gym.render.replay``) for the replay page."""
    env = gym.make(diffdrive_gym.ENV_ID)
    episodes, summary = {}, {}
    for name in agent_names:
        agent = make_agent(name, env=env, **agent_kwargs.get(name, {}))
        episodes[name], summary[name] = evaluate_agent(env, agent, n_random, records)
    env.close()
    return episodes, summary


COLUMNS = [
    ("mean \\|e\\| (cm)", "mean_abs_cte_m", 100.0, "{:.2f}"),
    ("ss RMS e (cm)", "ss_rms_cte_m", 100.0, "{:.3g}"),
    ("max ss RMS e (cm)", "max_ss_rms_cte_m", 100.0, "{:.3g}"),
    ("post case ss RMS e (cm)", "post_case_ss_rms_cte_m", 100.0, "{:.3g}"),
    ("mean \\|v - v_ref\\| (m/s)", "mean_speed_error_mps", 1.0, "{:.3f}"),
    ("distance (m)", "distance_m", 1.0, "{:.2f}"),
    ("effort", "effort", 1.0, "{:.3f}"),
    ("roughness", "roughness", 1.0, "{:.3g}"),
    ("return", "return", 1.0, "{:.1f}"),
    ("terminations", "terminations", 1.0, "{:d}"),
]


def markdown_table(summary: dict[str, dict[str, float]],
                   columns: list[tuple[str, str, float, str]] = COLUMNS) -> str:
    header = "| agent | " + " | ".join(c[0] for c in columns) + " |"
    rule = "|---" * (len(columns) + 1) + "|"
    rows = []
    for name, table in summary.items():
        cells = []
        for _, key, scale, fmt in columns:
            value = table[key] * scale if scale != 1.0 else table[key]
            cells.append(fmt.format(int(value) if fmt == "{:d}" else value))
        rows.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join([header, rule, *rows])


def plot(episodes: dict[str, list[Episode]], summary: dict[str, dict[str, float]],
         out: Path) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    paths = []
    fig, (ax_path, ax_zoom) = plt.subplots(2, 1, figsize=(9, 6.5), sharex=True)
    for name, runs in episodes.items():
        ax_path.plot(runs[0].pose[:, 0], runs[0].pose[:, 1], label=name)
        ax_zoom.plot(runs[0].pose[:, 0], 100 * runs[0].pose[:, 1], label=name)
    for ax in (ax_path, ax_zoom):
        ax.axhline(0.0, color="k", lw=0.8, ls="--")
        ax.grid(alpha=0.3)
    ax_path.set_ylabel("y (m)")
    ax_path.set_title("Post's case: K2 = 0.99, start on the line, 20 s")
    ax_path.legend()
    ax_zoom.set_ylim(-5, 5)
    ax_zoom.set_ylabel("y (cm), zoom")
    ax_zoom.set_xlabel("x (m)")
    paths.append(out / "paths_post_case.png")
    fig.tight_layout()
    save_figure(fig, paths[-1])

    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    for name, runs in episodes.items():
        for ax, run in zip(axes, runs[:2], strict=False):
            ax.plot(run.t, 100 * run.cross_track_error, label=name)
    first_runs = episodes[next(iter(episodes))]
    for ax, run in zip(axes, first_runs[:2], strict=False):
        ax.set_title(run.name)
        ax.set_xlabel("t (s)")
        ax.set_ylabel("cross-track error (cm), symlog")
        ax.set_yscale("symlog", linthresh=0.1)
        ax.grid(alpha=0.3)
        ax.legend()
    paths.append(out / "cross_track_error.png")
    fig.tight_layout()
    save_figure(fig, paths[-1])

    fig, ax = plt.subplots(figsize=(8, 4))
    names = list(summary)
    x = np.arange(len(names))
    for offset, (key, label) in zip((-0.2, 0.2), (("mean_abs_cte_m", "mean |e|"),
                                                  ("ss_rms_cte_m", "steady-state RMS e")),
                                    strict=True):
        ax.bar(x + offset, [100 * summary[n][key] for n in names], width=0.4, label=label)
    ax.set_xticks(x, names)
    ax.set_yscale("log")
    ax.set_ylabel("cm (log scale)")
    ax.set_title(f"Evaluation set: {summary[names[0]]['episodes']} episodes, "
                 "K1, K2 in (0.9, 1.1)")
    ax.legend()
    ax.grid(alpha=0.3, axis="y")
    paths.append(out / "summary.png")
    fig.tight_layout()
    save_figure(fig, paths[-1])
    return paths


# --------------------------------------------------------------------------- path task

PATH_POST_K = (1.0, 0.99)


def path_shapes() -> dict[str, np.ndarray]:
    """The named shapes of the path set: waypoints (m) by name.

    The figure-eight starts at its right lobe's tip, not at its crossing: at the crossing
    the env's first (global) nearest-point search may match the other branch when the
    start offset points towards it (heading error near pi/2 at reset, terminated on the
    first step whatever the agent does).
    """
    from diffdrive_gym.tasks.path import geometry as paths

    eight = paths.figure_eight_waypoints()[:-1]
    tip = int(np.argmax(eight[:, 0]))  # the right lobe's tip: see the note below
    eight = np.vstack([np.roll(eight, -tip, axis=0), eight[tip:tip + 1]])
    return {"circle R=5": paths.circle_waypoints(5.0),
            "figure-eight": eight,
            "sine lane": paths.sine_lane_waypoints()}


def path_evaluation_set(n_random: int = 12, seed: int = EVALUATION_SEED
                        ) -> list[tuple[str, dict, int]]:
    """(name, reset options, reset seed) of every path evaluation episode.

    Each named shape (:func:`path_shapes`) with K2 = 0.99 and with K1, K2 uniform in
    (0.9, 1.1), then ``n_random`` of the env's random paths with K1, K2 in (0.9, 1.1).
    The env draws the start offset (+-0.5 m) and heading (+-0.3 rad) and the random paths
    from the reset seed, so the set is the same on every run.
    """
    rng = np.random.default_rng(seed)
    episodes = []
    for k, (shape, waypoints) in enumerate(path_shapes().items()):
        episodes.append((f"{shape} K2=0.99", {"path": waypoints,
                                              "motor_constants": PATH_POST_K}, seed + k))
        k1, k2 = rng.uniform(0.9, 1.1, size=2)
        episodes.append((f"{shape} random K", {"path": waypoints,
                                               "motor_constants": (k1, k2)}, seed + 10 + k))
    for k in range(n_random):
        k1, k2 = rng.uniform(0.9, 1.1, size=2)
        episodes.append((f"random path {k}", {"motor_constants": (k1, k2)}, seed + 100 + k))
    return episodes


SHAPE_CHECKS = ("circle R=6", "S-bend R=6")
"""The shapes of :func:`path_shape_set`: a circle of radius 6 m
(``circle_waypoints(6.0)``) and ``s_bend_waypoints()`` (two 90 degree bends of radius
6 m)."""
ON_PATH = "on the path"


def path_shape_set(n_per_shape: int = 8, seed: int = EVALUATION_SEED
                   ) -> list[tuple[str, dict, int]]:
    """(name, reset options, reset seed) of the shape check: per shape of
    :data:`SHAPE_CHECKS`, one episode starting on the path at rest with K2 = 0.99 (its
    name ends with :data:`ON_PATH`), then ``n_per_shape`` with the start offset and
    heading drawn by the env from the reset seed, the first with K2 = 0.99, the others
    with K1, K2 uniform in (0.9, 1.1) (from ``seed + 1``, so not the evaluation set's)."""
    from diffdrive_gym.tasks.path import geometry as paths

    waypoints = dict(zip(SHAPE_CHECKS, (paths.circle_waypoints(6.0),
                                        paths.s_bend_waypoints()), strict=True))
    rng = np.random.default_rng(seed + 1)
    cases = []
    for k, shape in enumerate(SHAPE_CHECKS):
        path = waypoints[shape]
        cases.append((f"{shape} K2=0.99 {ON_PATH}", {
            "path": path, "motor_constants": PATH_POST_K, "initial_pose": (0.0, 0.0, 0.0)},
            seed))
        for j in range(n_per_shape):
            k1, k2 = PATH_POST_K if j == 0 else rng.uniform(0.9, 1.1, size=2)
            cases.append((f"{shape} {'K2=0.99' if j == 0 else f'random K {j}'}",
                          {"path": path, "motor_constants": (k1, k2)},
                          seed + 200 + 20 * k + j))
    return cases


def summarise_shapes(runs: list[Episode]) -> dict[str, Any]:
    """One agent's shape-check row: per shape, the mean |e| (m) over the episodes with
    drawn starts (``<shape> mean_abs_cte_m``) and of the one on the path (``<shape>
    on_path_mean_abs_cte_m``), and the terminations over all."""
    table: dict[str, Any] = {}
    for shape in SHAPE_CHECKS:
        mine = [run for run in runs if run.name.startswith(shape)]
        drawn = [np.mean(np.abs(r.cross_track_error)) for r in mine
                 if not r.name.endswith(ON_PATH)]
        on_path = [np.mean(np.abs(r.cross_track_error)) for r in mine
                   if r.name.endswith(ON_PATH)]
        table[f"{shape} mean_abs_cte_m"] = float(np.mean(drawn))
        table[f"{shape} on_path_mean_abs_cte_m"] = float(np.mean(on_path))
    table["terminations"] = int(sum(run.terminated for run in runs))
    table["episodes"] = len(runs)
    return table


SHAPE_COLUMNS = [
    *(column for shape in SHAPE_CHECKS for column in (
        (f"{shape} mean \\|e\\| (cm)", f"{shape} mean_abs_cte_m", 100.0, "{:.3f}"),
        (f"{shape} {ON_PATH} (cm)", f"{shape} on_path_mean_abs_cte_m", 100.0, "{:.3g}"))),
    ("terminations", "terminations", 1.0, "{:d}"),
]


def summarise_path(runs: list[Episode], v_ref: float, duration: float) -> dict[str, Any]:
    """One agent's path table row (means over episodes unless named otherwise)."""
    per_episode = [{**run.metrics(v_ref), "progress_m": float(run.progress[-1])}
                   for run in runs]
    keys = ("mean_abs_cte_m", "ss_rms_cte_m", "mean_speed_error_mps", "progress_m",
            "effort", "roughness", "return")
    table: dict[str, Any] = {key: float(np.mean([m[key] for m in per_episode]))
                             for key in keys}
    table["max_abs_cte_m"] = float(max(np.max(np.abs(r.cross_track_error)) for r in runs))
    table["max_ss_rms_cte_m"] = float(max(m["ss_rms_cte_m"] for m in per_episode))
    circles = [m["ss_rms_cte_m"] for run, m in zip(runs, per_episode, strict=True)
               if run.name.startswith("circle")]
    table["circle_ss_rms_cte_m"] = float(max(circles)) if circles else float("nan")
    table["min_progress_fraction"] = float(min(m["progress_m"] for m in per_episode)
                                           / (v_ref * duration))
    table["terminations"] = int(sum(m["terminated"] for m in per_episode))
    table["episodes"] = len(runs)
    table["per_episode"] = {run.name: m for run, m in zip(runs, per_episode, strict=True)}
    return table


def evaluate_path(agent_names: list[str], agent_kwargs: dict[str, dict], n_random: int,
                  records: list | None = None, n_per_shape: int = 0
                  ) -> tuple[dict[str, list[Episode]], dict[str, dict[str, Any]],
                             dict[str, dict[str, Any]]]:
    """Every agent on :func:`path_evaluation_set` (DiffDrivePath-v0, 20 s episodes); with
    ``records``, recorded there too. With ``n_per_shape`` > 0 each agent also runs
    :func:`path_shape_set` (:func:`summarise_shapes`: the third dict, else empty)."""
    env = gym.make(PATH_ENV_ID)
    episodes, summary, shapes = {}, {}, {}
    for name in agent_names:
        agent = make_agent(name, env=env, **agent_kwargs.get(name, {}))
        episodes[name], summary[name] = evaluate_agent_path(env, agent, n_random, records)
        if n_per_shape > 0:
            shapes[name] = summarise_shapes(run_cases(env, agent, path_shape_set(n_per_shape),
                                                      None))
    env.close()
    return episodes, summary, shapes


def evaluate_agent_path(env: gym.Env, agent: Any, n_random: int, records: list | None = None
                        ) -> tuple[list[Episode], dict[str, Any]]:
    """One agent on :func:`path_evaluation_set` in ``env`` (DiffDrivePath-v0): its
    episodes and its table row (:func:`summarise_path`); with ``records``, recorded there
    too."""
    task = env.unwrapped.task
    duration = env.spec.max_episode_steps * task.control_dt
    start = time.perf_counter()
    runs = run_cases(recorded(env, agent.name, records), agent, path_evaluation_set(n_random),
                     records)
    table = summarise_path(runs, task.v_ref, duration)
    table["eval_wall_s"] = time.perf_counter() - start
    return runs, table


PATH_COLUMNS = [
    ("mean \\|e\\| (cm)", "mean_abs_cte_m", 100.0, "{:.2f}"),
    ("ss RMS e (cm)", "ss_rms_cte_m", 100.0, "{:.3g}"),
    ("max ss RMS e (cm)", "max_ss_rms_cte_m", 100.0, "{:.3g}"),
    ("max \\|e\\| (cm)", "max_abs_cte_m", 100.0, "{:.3g}"),
    ("circle ss RMS e (cm)", "circle_ss_rms_cte_m", 100.0, "{:.3g}"),
    ("mean \\|v - v_ref\\| (m/s)", "mean_speed_error_mps", 1.0, "{:.3f}"),
    ("progress (m)", "progress_m", 1.0, "{:.2f}"),
    ("min progress (of v_ref T)", "min_progress_fraction", 1.0, "{:.3f}"),
    ("effort", "effort", 1.0, "{:.3f}"),
    ("roughness", "roughness", 1.0, "{:.3g}"),
    ("return", "return", 1.0, "{:.1f}"),
    ("terminations", "terminations", 1.0, "{:d}"),
]


def plot_path(episodes: dict[str, list[Episode]], out: Path) -> list[Path]:
    """Figure-eight paths of every agent (with the reference) and cross-track errors."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    first = episodes[next(iter(episodes))]
    eight = next(k for k, run in enumerate(first) if run.name.startswith("figure-eight"))
    circle = next(k for k, run in enumerate(first) if run.name.startswith("circle"))
    written = []
    fig, ax = plt.subplots(figsize=(9, 5))
    reference = first[eight].reference
    ax.plot(reference[:, 0], reference[:, 1], color="k", lw=2.5, alpha=0.3, label="path")
    for name, runs in episodes.items():
        ax.plot(runs[eight].pose[:, 0], runs[eight].pose[:, 1], lw=1.0, label=name)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(f"{first[eight].name}: 20 s, start offset and heading drawn by the env")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper right", fontsize=8)
    written.append(out / "paths_figure_eight.png")
    fig.tight_layout()
    save_figure(fig, written[-1])

    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    for ax, k in zip(axes, (eight, circle), strict=True):
        for name, runs in episodes.items():
            ax.plot(runs[k].t, 100 * runs[k].cross_track_error, label=name)
        ax.set_title(first[k].name)
        ax.set_xlabel("t (s)")
        ax.set_ylabel("cross-track error (cm), symlog")
        ax.set_yscale("symlog", linthresh=0.1)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    written.append(out / "path_cross_track_error.png")
    fig.tight_layout()
    save_figure(fig, written[-1])
    return written


def main_path(args: argparse.Namespace, agent_kwargs: dict[str, dict]) -> int:
    """``--task path``: evaluate, print and write the table, the JSON and the plots."""
    records: list | None = [] if args.html else None
    episodes, summary, shapes = evaluate_path(args.agents, agent_kwargs, args.episodes,
                                              records, args.shape_episodes)
    table = markdown_table(summary, PATH_COLUMNS)
    print(table)
    write_atomically(args.out / "results_path.md", table + "\n")
    write_atomically(args.out / "results_path.json", json.dumps(summary, indent=2))
    if shapes:
        table = markdown_table(shapes, SHAPE_COLUMNS)
        print(f"\nShape check ({args.shape_episodes} drawn starts + 1 on the path per "
              f"shape):\n{table}")
        write_atomically(args.out / "results_path_shapes.md", table + "\n")
        write_atomically(args.out / "results_path_shapes.json", json.dumps(shapes, indent=2))
    if records is not None:
        write_replay_page(args.out, records, f"{PATH_ENV_ID}: the path evaluation set")
    if args.plots:
        for path in plot_path(episodes, args.out):
            print(f"wrote {path}")
    return 0


def record_videos(agent_names: list[str], agent_kwargs: dict[str, dict], out: Path) -> None:
    from gymnasium.wrappers import RecordVideo

    for name in agent_names:
        env = RecordVideo(gym.make(diffdrive_gym.ENV_ID, render_mode="rgb_array"),
                          video_folder=str(out / "videos" / name), name_prefix=name,
                          episode_trigger=lambda _: True, disable_logger=True)
        run_episode(env, make_agent(name, env=env, **agent_kwargs.get(name, {})), name,
                    POST_CASE)
        env.close()


def write_replay_page(out: Path, records: list, title: str) -> None:
    """``--html``: the recorded episodes as one replay page in ``out/replay``."""
    from diffdrive_gym.render.replay import write_replay

    paths = write_replay(out / "replay", records, title)
    size = sum(path.stat().st_size for path in paths)
    print(f"wrote {out / 'replay' / 'index.html'} ({len(records)} episodes, {size:,} bytes)")


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--task", choices=("line", "path", "parking", "robustness"),
                        default="line",
                        help="line: DiffDriveLine-v0; path: DiffDrivePath-v0; parking: "
                             "DiffDriveParkingFlat-v0 (move_to_pose, PPO); robustness: "
                             "DiffDriveLine-v1 under seven conditions (robustness.py)")
    parser.add_argument("--agents", nargs="+", default=None,
                        choices=[*AGENT_NAMES, *OPTIONAL_AGENTS, *PARKING_AGENTS],
                        help="default: the task's (parking: move_to_pose and ppo; else "
                             "every tracking agent)")
    parser.add_argument("--ppo-model", default=None, help="default: the shipped policy")
    parser.add_argument("--ppo-stats", default=None, help="default: vecnormalize.pkl beside it")
    parser.add_argument("--rllib-checkpoint", type=Path, default=None,
                        help="an RLlib checkpoint (train_rllib.py --out DIR: DIR/checkpoint);"
                             " adds the 'rllib' agent")
    parser.add_argument("--episodes", type=int, default=None,
                        help="random episodes (line: 24, + the post case; path: 12, + the "
                             "named shapes)")
    parser.add_argument("--shape-episodes", type=int, default=8,
                        help="path task: episodes with drawn starts per shape of the shape "
                             "check (a 6 m circle, an S-bend; + 1 on the path each); 0: none")
    parser.add_argument("--out", type=Path, default=Path("outputs/eval"))
    parser.add_argument("--no-plots", dest="plots", action="store_false")
    parser.add_argument("--video", action="store_true")
    parser.add_argument("--html", action="store_true",
                        help="also write the evaluation set's episodes as one replay page, "
                             "OUT/replay/index.html (every agent side by side per episode)")
    args = parser.parse_args(argv)
    if args.agents is None:
        args.agents = list(parking_evaluation.DEFAULT_AGENTS if args.task == "parking"
                           else AGENT_NAMES)
    if args.task == "parking" and (args.html or args.video or args.rllib_checkpoint):
        parser.error("--task parking writes its table and plots; --html, --video and "
                     "--rllib-checkpoint are for the tracking tasks")
    if args.html and args.task == "robustness":
        parser.error("--html writes the line or path evaluation set; not with --task robustness")
    if args.task == "robustness":
        unsupported = [name for name in args.agents if name not in ROBUSTNESS_AGENTS]
        if unsupported or args.rllib_checkpoint or args.ppo_stats:
            parser.error(f"--task robustness runs the agents {list(ROBUSTNESS_AGENTS)} "
                         "with the PPO statistics beside --ppo-model; got "
                         f"{unsupported or '--rllib-checkpoint / --ppo-stats'}")
        if args.episodes is None:
            args.episodes = ROBUSTNESS_EPISODES
    if args.episodes is None:
        args.episodes = {"line": 24, "parking": parking_evaluation.DEFAULT_EPISODES}.get(
            args.task, 12)
    if args.episodes < 1 and args.task in ("line", "parking"):
        parser.error(f"--episodes must be >= 1, got {args.episodes}")
    if args.episodes < 0:
        parser.error(f"--episodes must be >= 0, got {args.episodes}")
    if args.shape_episodes < 0:
        parser.error(f"--shape-episodes must be >= 0, got {args.shape_episodes}")
    if args.video and args.task == "path":
        parser.error("--video records the line task's post case; not with --task path")
    if args.rllib_checkpoint is not None and "rllib" not in args.agents:
        args.agents.append("rllib")
    if "rllib" in args.agents and args.rllib_checkpoint is None:
        parser.error("the 'rllib' agent needs --rllib-checkpoint PATH")
    return args


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    agent_kwargs = {"ppo": {"model_path": args.ppo_model, "stats_path": args.ppo_stats},
                    "rllib": {"checkpoint": args.rllib_checkpoint}}
    if args.task == "path":
        return main_path(args, agent_kwargs)
    if args.task == "parking":
        return parking_evaluation.main_parking(args.agents, agent_kwargs, args.episodes,
                                               args.out, args.plots)
    if args.task == "robustness":
        return robustness_main(["--agents", *args.agents, "--episodes", str(args.episodes),
                                "--out", str(args.out),
                                *(["--ppo-model", args.ppo_model] if args.ppo_model else []),
                                *(["--gif"] if args.video else [])])
    records: list | None = [] if args.html else None
    episodes, summary = evaluate(args.agents, agent_kwargs, args.episodes, records)
    table = markdown_table(summary)
    print(table)
    write_atomically(args.out / "results.md", table + "\n")
    write_atomically(args.out / "results.json", json.dumps(summary, indent=2))
    if records is not None:
        write_replay_page(args.out, records, f"{diffdrive_gym.ENV_ID}: the evaluation set")
    if args.plots:
        for path in plot(episodes, summary, args.out):
            print(f"wrote {path}")
    if args.video:
        record_videos(args.agents, agent_kwargs, args.out)
        print(f"wrote videos to {args.out / 'videos'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
