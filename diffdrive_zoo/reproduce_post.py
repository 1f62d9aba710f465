"""Reproduce the post's three open-loop experiments under both hub-force laws.

The experiments (``seed/differential-drive-post.txt``, cells 25-27), robot at rest at the
origin facing +x:

1. ``circle``:   V1 = 24 V, V2 = 20 V for 30 s  (unbalanced voltages: a circle);
2. ``straight``: V1 = V2 = 20 V for 10 s        (matched motors: a straight line);
3. ``drift``:    K2 = 0.99, V1 = V2 = 24 V for 10 s (motor 2 one per cent weaker: the
   robot drifts about 2.5 m off course, the post's motivation for feedback control).

Each runs with ``hub_force="post"`` (the post's r*tau at the hubs) and ``"wheel"``
(tau/r, the physically consistent law and the package default). The script prints a
table of final pose and the lateral drift y(10 s) and saves PNG figures of the *path*
y versus x. (The post's first figure, titled "Robot Position", plotted columns 5 and 6
of its state, the velocities x' and y'; the circle figure shows that plot beside the
path.)

Usage::

    python scripts/reproduce_post.py [--out outputs/post] [--no-plots]
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
from pathlib import Path

import numpy as np

from diffdrive_gym import RobotParams, Trajectory, simulate
from diffdrive_gym.cache import save_figure
from diffdrive_gym.simulation.layout import HUB_FORCE_LAWS

DRIFT_TIME = 10.0
"""s, the time at which the lateral drift y is reported (the post's 10 s)."""

LAW_LABELS = {
    "post": "post: r·τ at the hubs (the post)",
    "wheel": "wheel: τ/r at the hubs (default)",
}
LAW_STYLES = {"post": {"color": "tab:red", "ls": "-"}, "wheel": {"color": "tab:blue", "ls": "--"}}


@dataclasses.dataclass(frozen=True)
class Experiment:
    """One open-loop run of the post.

    Attributes:
        name: short name, used in file names.
        title: a one-line description for plots and the table.
        voltages: V, the constant (V1, V2).
        t_final: s, duration.
        params: the robot.
    """

    name: str
    title: str
    voltages: tuple[float, float]
    t_final: float
    params: RobotParams


EXPERIMENTS: tuple[Experiment, ...] = (
    Experiment("circle", "V1 = 24 V, V2 = 20 V for 30 s", (24.0, 20.0), 30.0, RobotParams()),
    Experiment("straight", "V1 = V2 = 20 V for 10 s", (20.0, 20.0), 10.0, RobotParams()),
    Experiment("drift", "K2 = 0.99, V1 = V2 = 24 V for 10 s", (24.0, 24.0), 10.0,
               RobotParams(K2=0.99)),
)


def run_all() -> dict[tuple[str, str], Trajectory]:
    """Every experiment under every hub-force law, keyed by (experiment name, law)."""
    return {
        (experiment.name, law): simulate(
            experiment.voltages, experiment.t_final, params=experiment.params, hub_force=law
        )
        for experiment in EXPERIMENTS
        for law in HUB_FORCE_LAWS
    }


def value_at(traj: Trajectory, name: str, t: float) -> float:
    """The state ``name`` at time t s (linear interpolation between samples)."""
    return float(np.interp(t, traj.t, traj[name]))


def wrapped_degrees(angle: float) -> float:
    """An angle in rad as degrees in (-180, 180]."""
    degrees = math.degrees(angle) % 360.0
    return degrees - 360.0 if degrees > 180.0 else degrees


def summary_rows(runs: dict[tuple[str, str], Trajectory]) -> list[dict[str, float | str]]:
    """One row per (experiment, law): final x, y (m), theta (rad), heading (deg), y(10 s) (m)."""
    rows = []
    for (name, law), traj in runs.items():
        final = traj.states[-1]
        theta = float(final[traj.state_names.index("theta")])
        rows.append({
            "experiment": name,
            "law": law,
            "x": float(final[traj.state_names.index("x")]),
            "y": float(final[traj.state_names.index("y")]),
            "theta": theta,
            "heading_deg": wrapped_degrees(theta),
            "drift_10s": value_at(traj, "y", DRIFT_TIME),
        })
    return rows


def print_table(rows: list[dict[str, float | str]]) -> None:
    """The summary as a fixed-width text table on stdout."""
    header = (f"{'experiment':<10} {'law':<6} {'x [m]':>9} {'y [m]':>9} {'theta [rad]':>12} "
              f"{'heading [deg]':>14} {'y(10 s) [m]':>12}")
    print(header)
    print("-" * len(header))
    for row in rows:
        print(f"{row['experiment']:<10} {row['law']:<6} {row['x']:9.4f} {row['y']:9.4f} "
              f"{row['theta']:12.4f} {row['heading_deg']:14.2f} {row['drift_10s']:12.4f}")


def velocities(traj: Trajectory) -> tuple[np.ndarray, np.ndarray]:
    """x', y' of the wheel-base centre (m/s) from the wheel rates: what the post plotted."""
    r = traj.params.r
    speed = 0.5 * r * (traj["phi1_dot"] + traj["phi2_dot"])
    return speed * np.cos(traj["theta"]), speed * np.sin(traj["theta"])


def _plot_paths(ax, runs, name: str) -> None:
    for law in HUB_FORCE_LAWS:
        traj = runs[(name, law)]
        ax.plot(traj["x"], traj["y"], label=LAW_LABELS[law], **LAW_STYLES[law])
        ax.plot(traj["x"][-1], traj["y"][-1], "o", color=LAW_STYLES[law]["color"])
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize="small")


def plot_experiment(runs, experiment: Experiment, out: Path, plt) -> Path:
    """Path y vs x of one experiment, both laws overlaid; the circle adds the post's plot."""
    panels = 2 if experiment.name == "circle" else 1
    fig, axes = plt.subplots(1, panels, figsize=(6.0 * panels, 5.0), squeeze=False)
    ax = axes[0, 0]
    _plot_paths(ax, runs, experiment.name)
    ax.set_title(f"Robot path: {experiment.title}")
    if experiment.name == "straight":
        ax.set_ylim(-2, 2)  # as the post
    else:
        ax.set_aspect("equal", adjustable="datalim")
    if panels == 2:
        ax = axes[0, 1]
        for law in HUB_FORCE_LAWS:
            vx, vy = velocities(runs[(experiment.name, law)])
            ax.plot(vx, vy, label=LAW_LABELS[law], **LAW_STYLES[law])
        ax.set_title("Velocity (x', y'): the post's \"Robot Position\" plot")
        ax.set_xlabel("x' (m/s)")
        ax.set_ylabel("y' (m/s)")
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize="small")
        fig.text(0.5, 0.01, "The post's first figure, titled \"Robot Position\", plotted "
                 "xs[:, 5], xs[:, 6]: the velocities x', y' (right), not the path (left).",
                 ha="center", fontsize="small")
    fig.tight_layout(rect=(0, 0.04, 1, 1))
    path = out / f"{experiment.name}.png"
    save_figure(fig, path)
    return path


def plot_drift(runs, out: Path, plt) -> Path:
    """The README figure: the K2 = 0.99 path and y(t), the drift at 10 s marked."""
    fig, (ax_path, ax_y) = plt.subplots(1, 2, figsize=(12.0, 4.5))
    for law in HUB_FORCE_LAWS:
        traj = runs[("drift", law)]
        style = LAW_STYLES[law]
        drift = value_at(traj, "y", DRIFT_TIME)
        ax_path.plot(traj["x"], traj["y"], label=f"{LAW_LABELS[law]}: y(10 s) = {drift:.2f} m",
                     **style)
        ax_y.plot(traj.t, traj["y"], label=LAW_LABELS[law], **style)
        ax_y.plot(DRIFT_TIME, drift, "o", color=style["color"])
        ax_y.annotate(f"{drift:.2f} m", (DRIFT_TIME, drift), textcoords="offset points",
                      xytext=(-50, 8), color=style["color"])
    ax_path.axhline(0.0, color="k", lw=0.8, ls=":", label="intended course (y = 0)")
    ax_path.set_xlabel("x (m)")
    ax_path.set_ylabel("y (m)")
    ax_path.set_title("Path: motor 2 one per cent weaker (K2 = 0.99), 24 V on both")
    ax_path.legend(loc="lower left", fontsize="small")
    ax_path.grid(True, alpha=0.3)
    ax_y.set_xlabel("t (s)")
    ax_y.set_ylabel("lateral drift y (m)")
    ax_y.set_title("Open-loop drift off the x-axis")
    ax_y.legend(loc="lower left", fontsize="small")
    ax_y.grid(True, alpha=0.3)
    fig.tight_layout()
    path = out / "drift_k2_0.99.png"
    save_figure(fig, path)
    return path


def save_plots(runs: dict[tuple[str, str], Trajectory], out: Path) -> list[Path]:
    """All figures as PNG files in ``out`` (created); returns their paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    paths = [plot_experiment(runs, experiment, out, plt) for experiment in EXPERIMENTS]
    paths.append(plot_drift(runs, out, plt))
    return paths


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, default=Path("outputs/post"),
                        help="directory for the PNG figures (default: outputs/post)")
    parser.add_argument("--no-plots", action="store_true", help="print the table only")
    return parser.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    runs = run_all()
    rows = summary_rows(runs)
    print_table(rows)
    print()
    for row in rows:
        if row["experiment"] == "drift":
            print(f"lateral drift at 10 s, K2 = 0.99, hub_force={row['law']}: "
                  f"{row['drift_10s']:+.4f} m")
    print("(the post, post law: \"After 10 seconds, the robot is already 2.5 m off its "
          "intended course\")")
    if not args.no_plots:
        for path in save_plots(runs, args.out):
            print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
