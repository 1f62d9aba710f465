"""Draw a few frames of the robot driving a curve and save them as one PNG montage.

    python scripts/render_demo.py --out /tmp/render_demo.png

The robot starts at rest at the origin with 24 V on motor 1 and 20 V on motor 2, so it
speeds up and turns left, away from the line (the x-axis). The renderer is fed every
control period (0.05 s), so the trail builds up as it would in the env.
"""

from __future__ import annotations

import argparse
import os

import numpy as np

os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")

from diffdrive_gym import RobotParams, simulate  # noqa: E402
from diffdrive_gym.engine.shapes import DirectedLine, Reading  # noqa: E402
from diffdrive_gym.render import Renderer, tile_frames  # noqa: E402

CONTROL_DT = 0.05  # s


def render_drive(times: list[float], t_final: float = 5.0) -> list[np.ndarray]:
    """Frames at the given times (s) of the (24 V, 20 V) drive; each (400, 600, 3) uint8."""
    params = RobotParams()
    traj = simulate((24.0, 20.0), t_final, params=params)
    renderer = Renderer("rgb_array", render_fps=1.0 / CONTROL_DT)
    wanted = {round(t / CONTROL_DT) for t in times}
    frames = []
    for k in range(round(t_final / CONTROL_DT) + 1):
        i = int(np.argmin(np.abs(traj.t - k * CONTROL_DT)))
        state = dict(zip(traj.state_names, traj.states[i], strict=True))
        speed = 0.5 * params.r * (state["phi1_dot"] + state["phi2_dot"])
        frame = renderer.draw(
            pose=(state["x"], state["y"], state["theta"]),
            wheel_angles=(state["phi1"], state["phi2"]),
            shapes=[DirectedLine((0.0, 0.0), 0.0)],
            half_width=params.w, wheel_radius=params.r, wheel_thickness=params.t_w,
            readout=[Reading("cross-track", state["y"], "+.3f", "m"),
                     Reading("speed", speed, ".2f", "m/s")], time=float(traj.t[i]),
            title="DiffDriveLine-v0  (24 V, 20 V)",
        )
        if k in wanted:
            frames.append(frame)
    renderer.close()
    return frames


def save_png(image: np.ndarray, path: str) -> None:
    """Save an RGB image, uint8 (H, W, 3), as PNG (with pygame, the renderer's dependency)."""
    import pygame

    surface = pygame.surfarray.make_surface(np.ascontiguousarray(image.swapaxes(0, 1)))
    pygame.image.save(surface, path)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", required=True, help="path of the PNG montage to write")
    parser.add_argument("--times", type=float, nargs="+", default=[0.5, 1.5, 2.5, 3.5],
                        help="s, instants to show (within 0..5)")
    parser.add_argument("--columns", type=int, default=2, help="frames per row")
    args = parser.parse_args()
    if not all(0.0 <= t <= 5.0 for t in args.times):
        raise ValueError(f"--times must lie in [0, 5] s, got {args.times}")
    frames = render_drive(args.times)
    save_png(tile_frames(frames, args.columns, gap=6), args.out)
    print(f"wrote {args.out}: {len(frames)} frames")


if __name__ == "__main__":
    main()
