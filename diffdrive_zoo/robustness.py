"""Robustness table: every agent under the conditions a real robot meets.

    python scripts/robustness.py --out outputs/robustness        # --gif, --ppo-model M

Conditions, on DiffDriveLine-v1 (K1, K2 uniform in (0.9, 1.1) unless stated): nominal;
the low-cost robot's observation noise (``LOW_COST_ROBOT``); one and two control steps
(50, 100 ms) of actuation latency; a heavier robot (m_b 65 kg, Izz 6.5 kg m^2) with its
centre of mass 0.1 m ahead of the axle; K1, K2 in (0.8, 1.2); 60 s episodes. The
classical agents (PID, LQR, pure pursuit) are designed on the nominal robot, as an
engineer would, and PPO is the shipped policy of DiffDriveLine-v1. Each condition runs
the post's case (K2 = 0.99, start on the line) and ``--episodes`` seeded episodes.
Columns: mean |e|, steady-state (second half) RMS e and its maximum, the weave (peak to
peak e over the last 2 s: a limit cycle shows here, a slow offset does not),
terminations, distance along the line, effort and action roughness (mean
|a_t - a_(t-1)| per motor and step over the second half). Writes robustness.md,
robustness.json, steady_actions.png, latency.png and, with --gif, a GIF of PPO beside
open loop in the post's case drawn by the env's own renderer.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import diffdrive_gym  # noqa: F401
from agents import make_agent
from diffdrive_gym.cache import save_atomically, save_figure, write_atomically
from diffdrive_gym.tasks.tracking.task import LOW_COST_ROBOT
from diffdrive_zoo.rollout import rollouts

ENV_ID = "DiffDriveLine-v1"
AGENTS = ("open_loop", "pid", "lqr", "pure_pursuit", "ppo")
SEED = 4242
POST_CASE = {"motor_constants": (1.0, 0.99), "initial_pose": (0.0, 0.0, 0.0)}
EVALUATION_RANGE = {"motor_constant_range": (0.9, 1.1)}
WEAVE_STEPS = 40  # the last 2 s at the v1 control_dt of 0.05 s
EPISODES = 8  # seeded episodes per condition and agent by default (+ the post's case)
CONDITIONS: dict[str, dict[str, Any]] = {
    "nominal": {},
    "observation noise": {"observation_noise": LOW_COST_ROBOT["observation_noise"]},
    "latency 1 step": {"action_delay": 1},
    "latency 2 steps": {"action_delay": 2},
    "heavier, CoM ahead": {"params": {"m_b": 65.0, "Izz": 6.5, "d": 0.1}},
    "K in (0.8, 1.2)": {"motor_constant_range": (0.8, 1.2)},
    "60 s episodes": {"max_episode_steps": 1200},
}


def run_all(agent: Any, starts: list[tuple[dict | None, int]], **settings: Any
            ) -> list[dict[str, np.ndarray]]:
    """The episodes of ``starts`` ((options, seed) each) on DiffDriveLine-v1 with
    ``settings``, all at once (:func:`diffdrive_zoo.rollout.rollouts`), as :func:`run`
    records them one by one."""
    return [{"e": r.cross_track_error[1:], "progress": r.progress[1:], "a": r.actions,
             "terminated": r.terminated} for r in rollouts(ENV_ID, agent, starts, **settings)]


def run(env: gym.Env, agent: Any, seed: int, options: dict | None) -> dict[str, np.ndarray]:
    """One episode: per-step cross-track error (m), progress (m), actions (n, 2)."""
    obs, info = env.reset(seed=seed, options=options)
    agent.reset()
    errors, progress, actions, terminated, truncated = [], [], [], False, False
    while not (terminated or truncated):
        action = agent.act(obs)
        obs, _, terminated, truncated, info = env.step(action)
        errors.append(info["cross_track_error"])
        progress.append(info["progress"])
        actions.append(action)
    return {"e": np.array(errors), "progress": np.array(progress), "a": np.array(actions),
            "terminated": bool(terminated)}


def episode_metrics(episode: dict[str, np.ndarray]) -> dict[str, float]:
    """One episode's columns (SI units: m, fractions of v_max) from :func:`run`'s output."""
    e, a = episode["e"], episode["a"]
    half = len(e) // 2
    return {"mean_abs_cte_m": float(np.mean(np.abs(e))),
            "ss_rms_cte_m": float(np.sqrt(np.mean(e[half:] ** 2))),
            "weave_m": float(np.ptp(e[-WEAVE_STEPS:])),
            "distance_m": float(episode["progress"][-1]),
            "effort": float(np.mean(0.5 * np.sum(a**2, axis=1))),
            "roughness": float(np.mean(np.sum(np.abs(np.diff(a[half:], axis=0)), axis=1) / 2)),
            "terminated": float(episode["terminated"])}


def evaluate(agent_names: tuple[str, ...], n_episodes: int, ppo_model: str | None = None
             ) -> tuple[dict, dict[str, dict[str, list[dict]]]]:
    nominal = gym.make(ENV_ID)  # the agents are designed on the nominal robot
    agents = {name: make_agent(name, env=nominal, **(
        {"model_path": ppo_model} if name == "ppo" and ppo_model else {}))
        for name in agent_names}
    summary: dict[str, dict[str, dict[str, float]]] = {}
    runs: dict[str, dict[str, list[dict]]] = {}
    starts = [(POST_CASE, SEED), *((None, SEED + k) for k in range(1, n_episodes + 1))]
    for condition, settings in CONDITIONS.items():
        env = gym.make(ENV_ID, **{**EVALUATION_RANGE, **settings})
        summary[condition], runs[condition] = {}, {}
        for name, agent in agents.items():
            episodes = run_all(agent, starts, **{**EVALUATION_RANGE, **settings})
            per = [episode_metrics(ep) for ep in episodes]
            row = {key: float(np.mean([m[key] for m in per])) for key in per[0]}
            row["max_ss_rms_cte_m"] = max(m["ss_rms_cte_m"] for m in per)
            row["terminations"] = int(sum(m["terminated"] for m in per))
            row["distance_fraction"] = row["distance_m"] / (
                env.unwrapped.task.v_ref * env.unwrapped.task.control_dt
                * env.spec.max_episode_steps)
            del row["terminated"]
            summary[condition][name] = row
            runs[condition][name] = episodes
        env.close()
    return summary, runs


COLUMNS = [("mean \\|e\\| (cm)", "mean_abs_cte_m", 100.0, "{:.2f}"),
           ("ss RMS e (cm)", "ss_rms_cte_m", 100.0, "{:.3g}"),
           ("max ss RMS e (cm)", "max_ss_rms_cte_m", 100.0, "{:.3g}"),
           ("weave, last 2 s (cm p-p)", "weave_m", 100.0, "{:.2g}"),
           ("terminations", "terminations", 1.0, "{:d}"),
           ("distance (% of v_ref T)", "distance_fraction", 100.0, "{:.1f}"),
           ("effort", "effort", 1.0, "{:.3f}"),
           ("roughness", "roughness", 1.0, "{:.2g}")]


def markdown(summary: dict) -> str:
    lines = ["| condition | agent | " + " | ".join(c[0] for c in COLUMNS) + " |",
             "|---|---" + "|---" * len(COLUMNS) + "|"]
    for condition, rows in summary.items():
        for name, row in rows.items():
            cells = [fmt.format(int(row[key]) if fmt == "{:d}" else row[key] * scale)
                     for _, key, scale, fmt in COLUMNS]
            lines.append(f"| {condition} | {name} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def plot(runs: dict, out: Path) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    written = []
    v0_env = gym.make("DiffDriveLine-v0", **EVALUATION_RANGE)
    v0 = run(v0_env, make_agent("ppo", env=v0_env), SEED, POST_CASE)  # the v0 policy
    fig, axes = plt.subplots(1, 3, figsize=(15, 3.8))
    for ax, (label, episode) in zip(axes, (("ppo (v1, shipped)", runs["nominal"]["ppo"][0]),
                                           ("lqr", runs["nominal"]["lqr"][0]),
                                           ("ppo (v0 policy)", v0)), strict=True):
        actions = episode["a"][-40:]  # the post's case, last 2 s
        t = 18.0 + 0.05 * np.arange(1, len(actions) + 1)
        ax.step(t, actions[:, 0], where="post", label="a1 (motor 1)")
        ax.step(t, actions[:, 1], where="post", label="a2 (motor 2)")
        ax.set_title(f"{label}: post's case, 18-20 s")
        ax.set_xlabel("t (s)")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("action (fraction of 24 V)")
    axes[0].legend()
    fig.tight_layout()
    written.append(save_figure(fig, out / "steady_actions.png"))

    fig, axes = plt.subplots(1, 3, figsize=(13, 3.8), sharey=True)
    for ax, condition in zip(axes, ("nominal", "latency 1 step", "latency 2 steps"),
                             strict=True):
        for name, episodes in runs[condition].items():
            if name == "open_loop":
                continue
            e = episodes[min(1, len(episodes) - 1)]["e"]  # the first seeded one, if any
            ax.plot(0.05 * np.arange(1, len(e) + 1), 100 * e, label=name)
        ax.set_title(condition)
        ax.set_xlabel("t (s)")
        ax.set_yscale("symlog", linthresh=0.1)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("cross-track error (cm), symlog")
    axes[0].legend()
    fig.tight_layout()
    written.append(save_figure(fig, out / "latency.png"))
    return written


def write_gif(out: Path, ppo_model: str | None = None, seconds: float = 12.0,
              every: int = 2) -> Path:
    """PPO beside open loop in the post's case, each drawn by the env's renderer."""
    import imageio.v2 as imageio

    from diffdrive_gym.render import tile_frames

    frames: dict[str, list[np.ndarray]] = {}
    for name in ("ppo", "open_loop"):
        env = gym.make(ENV_ID, render_mode="rgb_array")
        agent = make_agent(name, env=env, **(
            {"model_path": ppo_model} if name == "ppo" and ppo_model else {}))
        obs, _ = env.reset(seed=SEED, options=POST_CASE)
        agent.reset()
        frames[name] = [env.render()]
        for step in range(int(seconds / env.unwrapped.task.control_dt)):
            obs, *_ = env.step(agent.act(obs))
            frame = env.render()
            if step % every == every - 1:
                frames[name].append(frame)
        env.close()
    tiled = [tile_frames([a[::2, ::2], b[::2, ::2]], 2, gap=4)
             for a, b in zip(frames["ppo"], frames["open_loop"], strict=True)]
    path = out / "ppo_vs_open_loop.gif"
    save_atomically(lambda p: imageio.mimsave(p, tiled, format="GIF", duration=0.1 * every,
                                              loop=0), path)
    return path


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--agents", nargs="+", default=list(AGENTS), choices=AGENTS)
    parser.add_argument("--episodes", type=int, default=EPISODES, help="seeded episodes per "
                        "condition and agent (+ the post's case)")
    parser.add_argument("--out", type=Path, default=Path("outputs/robustness"))
    parser.add_argument("--ppo-model", default=None,
                        help="default: the policy shipped for DiffDriveLine-v1")
    parser.add_argument("--gif", action="store_true")
    args = parser.parse_args(argv)
    if args.episodes < 0:
        parser.error(f"--episodes must be >= 0, got {args.episodes}")
    return args


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    summary, runs = evaluate(tuple(args.agents), args.episodes, args.ppo_model)
    table = markdown(summary)
    print(table)
    write_atomically(args.out / "robustness.md", table + "\n")
    write_atomically(args.out / "robustness.json", json.dumps(summary, indent=2) + "\n")
    for path in plot(runs, args.out) if {"ppo", "lqr"} <= set(args.agents) else []:
        print(f"wrote {path}")
    if args.gif:
        print(f"wrote {write_gif(args.out, args.ppo_model)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
