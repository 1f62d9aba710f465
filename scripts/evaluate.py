"""Evaluate every agent on one fixed, seeded set of DiffDriveLine-v0 episodes.

    python scripts/evaluate.py --out outputs/eval                       # shipped PPO policy
    python scripts/evaluate.py --ppo-model runs/ppo/model.zip --out outputs/eval
    python scripts/evaluate.py --agents pid lqr --video --out outputs/eval
    python scripts/evaluate.py --rllib-checkpoint runs/rllib/checkpoint --out outputs/eval
                                        # + the RLlib policy (needs ray: the rllib venv)

The set (``evaluation_set``): the post's case (K2 = 0.99, starting on the line) and
episodes with K1, K2 uniform in (0.9, 1.1), beyond the training range (0.95, 1.05), start
offsets in +-0.5 m and headings in +-0.3 rad, drawn from a fixed seed. Prints a table per
agent and writes results.json, results.md and plots (paths in the post's case, cross-track
error over time, a summary bar chart) to --out; --video records the post's case per agent.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import sys
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import diffdrive_gym
from agents import AGENT_NAMES, OPTIONAL_AGENTS, make_agent

EVALUATION_SEED = 2026
POST_CASE = {"motor_constants": (1.0, 0.99), "initial_pose": (0.0, 0.0, 0.0)}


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

    def metrics(self, v_ref: float, line_heading: float = 0.0) -> dict[str, float]:
        half = len(self.t) // 2
        direction = np.array([np.cos(line_heading), np.sin(line_heading)])
        return {
            "mean_abs_cte_m": float(np.mean(np.abs(self.cross_track_error))),
            "ss_rms_cte_m": float(np.sqrt(np.mean(self.cross_track_error[half:] ** 2))),
            "mean_speed_error_mps": float(np.mean(np.abs(self.speed - v_ref))),
            "distance_m": float((self.pose[-1, :2] - self.pose[0, :2]) @ direction),
            "effort": float(np.mean(0.5 * np.sum(self.actions**2, axis=1))),
            "return": float(np.sum(self.rewards)),
            "terminated": float(self.terminated),
        }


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


def run_episode(env: gym.Env, agent: Any, name: str, options: dict) -> Episode:
    obs, info = env.reset(seed=0, options=options)
    agent.reset()
    poses, errors, speeds, actions, rewards = [info["pose"]], [info["cross_track_error"]], \
        [info["speed"]], [], []
    terminated = truncated = False
    while not (terminated or truncated):
        action = agent.act(obs)
        obs, reward, terminated, truncated, info = env.step(action)
        poses.append(info["pose"])
        errors.append(info["cross_track_error"])
        speeds.append(info["speed"])
        actions.append(np.clip(action, -1, 1))
        rewards.append(reward)
    dt = env.unwrapped.task.control_dt
    return Episode(name, dt * np.arange(len(poses)), np.array(poses), np.array(errors),
                   np.array(speeds), np.array(actions), np.array(rewards), bool(terminated))


def evaluate(agent_names: list[str], agent_kwargs: dict[str, dict], n_random: int
             ) -> tuple[dict[str, list[Episode]], dict[str, dict[str, float]]]:
    env = gym.make(diffdrive_gym.ENV_ID)
    v_ref = env.unwrapped.task.v_ref
    episodes, summary = {}, {}
    for name in agent_names:
        agent = make_agent(name, **agent_kwargs.get(name, {}))
        start = time.perf_counter()
        runs = [run_episode(env, agent, label, options)
                for label, options in evaluation_set(n_random)]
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
        episodes[name], summary[name] = runs, table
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
    ("return", "return", 1.0, "{:.1f}"),
    ("terminations", "terminations", 1.0, "{:d}"),
]


def markdown_table(summary: dict[str, dict[str, float]]) -> str:
    header = "| agent | " + " | ".join(c[0] for c in COLUMNS) + " |"
    rule = "|---" * (len(COLUMNS) + 1) + "|"
    rows = []
    for name, table in summary.items():
        cells = []
        for _, key, scale, fmt in COLUMNS:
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
    fig.savefig(paths[-1], dpi=110)
    plt.close(fig)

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
    fig.savefig(paths[-1], dpi=110)
    plt.close(fig)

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
    fig.savefig(paths[-1], dpi=110)
    plt.close(fig)
    return paths


def record_videos(agent_names: list[str], agent_kwargs: dict[str, dict], out: Path) -> None:
    from gymnasium.wrappers import RecordVideo

    for name in agent_names:
        env = RecordVideo(gym.make(diffdrive_gym.ENV_ID, render_mode="rgb_array"),
                          video_folder=str(out / "videos" / name), name_prefix=name,
                          episode_trigger=lambda _: True, disable_logger=True)
        run_episode(env, make_agent(name, **agent_kwargs.get(name, {})), name, POST_CASE)
        env.close()


def write_atomically(path: Path, text: str) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--agents", nargs="+", default=list(AGENT_NAMES),
                        choices=[*AGENT_NAMES, *OPTIONAL_AGENTS])
    parser.add_argument("--ppo-model", default=None, help="default: the shipped policy")
    parser.add_argument("--ppo-stats", default=None, help="default: vecnormalize.pkl beside it")
    parser.add_argument("--rllib-checkpoint", type=Path, default=None,
                        help="an RLlib checkpoint (train_rllib.py --out DIR: DIR/checkpoint);"
                             " adds the 'rllib' agent")
    parser.add_argument("--episodes", type=int, default=24, help="random episodes (+ post case)")
    parser.add_argument("--out", type=Path, default=Path("outputs/eval"))
    parser.add_argument("--no-plots", dest="plots", action="store_false")
    parser.add_argument("--video", action="store_true")
    args = parser.parse_args(argv)
    if args.episodes < 1:
        parser.error(f"--episodes must be >= 1, got {args.episodes}")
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
    episodes, summary = evaluate(args.agents, agent_kwargs, args.episodes)
    table = markdown_table(summary)
    print(table)
    write_atomically(args.out / "results.md", table + "\n")
    write_atomically(args.out / "results.json", json.dumps(summary, indent=2))
    if args.plots:
        for path in plot(episodes, summary, args.out):
            print(f"wrote {path}")
    if args.video:
        record_videos(args.agents, agent_kwargs, args.out)
        print(f"wrote videos to {args.out / 'videos'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
