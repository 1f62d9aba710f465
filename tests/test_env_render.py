"""Rendering through the envs: rgb_array frames, RecordVideo, the vector env and SB3.

The renderer itself is tested in ``test_render.py``; here only what goes through the
envs: frames of the right shape that change as the robot moves, a playable video from
``gymnasium.wrappers.RecordVideo``, ``render()`` of the vector env and the SB3 adapter,
"human" mode on a headless display, and pickling an env that has rendered.
"""

from __future__ import annotations

import os

os.environ["SDL_VIDEODRIVER"] = "dummy"
os.environ["SDL_AUDIODRIVER"] = "dummy"
os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")

import pickle  # noqa: E402
import warnings  # noqa: E402

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from gymnasium.utils.env_checker import check_env  # noqa: E402

from diffdrive_gym.integrations.sb3 import DiffDriveVecEnv  # noqa: E402
from diffdrive_gym.tasks import DiffDriveLineEnv, DiffDriveLineVectorEnv  # noqa: E402

ENV_ID = "DiffDriveLine-v0"
HEIGHT, WIDTH = 400, 600
STRAIGHT = {"motor_constants": (1.0, 1.0), "initial_pose": (0.0, 0.0, 0.0)}
FORWARD = np.array([0.6, 0.5], np.float32)  # drives forward, curving


def assert_frame(frame: np.ndarray) -> None:
    assert isinstance(frame, np.ndarray)
    assert frame.shape == (HEIGHT, WIDTH, 3) and frame.dtype == np.uint8
    assert frame.std() > 1.0  # not a blank canvas


def test_rgb_array_frames_have_the_right_shape_and_change_as_the_robot_moves() -> None:
    env = gym.make(ENV_ID, render_mode="rgb_array")
    env.reset(seed=0, options=STRAIGHT)
    start = env.render()
    assert_frame(start)
    np.testing.assert_array_equal(env.render(), start)  # same state, same picture
    frames = []
    for _ in range(3):
        for _ in range(5):
            env.step(FORWARD)
        frames.append(env.render())
    for frame in frames:
        assert_frame(frame)
    for before, after in zip([start, *frames[:-1]], frames, strict=True):
        assert np.mean(np.any(before != after, axis=2)) > 0.001  # pixels changed
    env.close()


def test_a_reset_starts_the_picture_afresh() -> None:
    env = DiffDriveLineEnv(render_mode="rgb_array")
    env.reset(seed=0, options=STRAIGHT)
    first = env.render()
    for _ in range(10):
        env.step(FORWARD)
    env.render()
    env.reset(seed=0, options=STRAIGHT)
    np.testing.assert_array_equal(env.render(), first)  # no trail left from before


@pytest.mark.parametrize("env_id", ["DiffDriveLine-v1", "DiffDrivePath-v1",
                                    "DiffDriveParking-v0"])
def test_gymnasium_checker_passes_with_rendering(env_id: str) -> None:
    env = gym.make(env_id, render_mode="rgb_array").unwrapped  # with a spec
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env)  # includes the render checks (this mode and the others)
    env.close()


def test_render_without_a_render_mode_warns_and_returns_none() -> None:
    env = DiffDriveLineEnv()
    env.reset(seed=0)
    with pytest.warns(UserWarning, match="render_mode"):
        assert env.render() is None


def test_record_video_writes_a_playable_file(tmp_path) -> None:
    moviepy = pytest.importorskip("moviepy")
    env = gym.make(ENV_ID, render_mode="rgb_array", max_episode_steps=30)
    folder = tmp_path / "videos"  # a new folder: RecordVideo warns about existing ones
    env = gym.wrappers.RecordVideo(env, video_folder=str(folder), name_prefix="line",
                                   episode_trigger=lambda episode: True, disable_logger=True)
    env.reset(seed=0, options=STRAIGHT)
    truncated = terminated = False
    while not (terminated or truncated):
        _, _, terminated, truncated, _ = env.step(FORWARD)
    env.close()
    videos = sorted(folder.glob("line-episode-0.mp4"))
    assert len(videos) == 1 and videos[0].stat().st_size > 1000
    clip = moviepy.VideoFileClip(str(videos[0]))
    try:
        assert tuple(clip.size) == (WIDTH, HEIGHT)
        assert clip.fps == pytest.approx(20.0)
        assert clip.duration == pytest.approx(31 / 20, abs=0.1)  # reset frame + 30 steps
        assert clip.get_frame(0.0).shape == (HEIGHT, WIDTH, 3)
    finally:
        clip.close()


def test_vector_env_renders_one_frame_per_env() -> None:
    venv = gym.make_vec(ENV_ID, num_envs=3, render_mode="rgb_array")
    assert isinstance(venv, DiffDriveLineVectorEnv)
    assert venv.metadata["render_fps"] == pytest.approx(20.0)
    venv.reset(seed=0, options=[STRAIGHT, {}, {}])
    start = venv.render()
    assert isinstance(start, tuple) and len(start) == 3
    for frame in start:
        assert_frame(frame)
    single = DiffDriveLineEnv(render_mode="rgb_array")
    single.reset(seed=0, options=STRAIGHT)
    np.testing.assert_array_equal(start[0], single.render())  # env 0 = a single env
    assert np.mean(np.any(start[1] != start[0], axis=2)) > 0.001  # env 1 starts elsewhere
    for _ in range(10):
        venv.step(np.tile(FORWARD, (3, 1)))
    moved = venv.render()
    assert_frame(moved[0])
    assert np.mean(np.any(moved[0] != start[0], axis=2)) > 0.001
    venv.close()


def test_vector_env_can_render_only_its_first_env() -> None:
    venv = gym.make_vec(ENV_ID, num_envs=3, render_mode="rgb_array", render_envs="first")
    venv.reset(seed=0)
    frames = venv.render()
    assert isinstance(frames, tuple) and len(frames) == 1
    assert_frame(frames[0])
    venv.close()


def test_sb3_adapter_renders() -> None:
    venv = DiffDriveVecEnv(2, render_mode="rgb_array")
    venv.reset()
    images = venv.get_images()
    assert len(images) == 2
    for image in images:
        assert_frame(image)
    frame = venv.render(mode="rgb_array")
    assert frame is not None and frame.ndim == 3 and frame.shape[2] == 3
    venv.close()


def test_human_mode_runs_headless() -> None:
    env = gym.make(ENV_ID, render_mode="human")
    env.reset(seed=0, options=STRAIGHT)  # renders by itself in human mode
    for _ in range(3):
        env.step(FORWARD)
    assert env.render() is None
    env.close()
    env.close()  # closing twice is fine


def test_an_env_that_has_rendered_can_be_pickled() -> None:
    """SubprocVecEnv / deepcopy of a rendering env: the renderer holds pygame objects."""
    env = DiffDriveLineEnv(render_mode="rgb_array")
    env.reset(seed=0, options=STRAIGHT)
    env.step(FORWARD)
    env.render()
    copy = pickle.loads(pickle.dumps(env))
    np.testing.assert_array_equal(copy.step(FORWARD)[0], env.step(FORWARD)[0])
    assert_frame(copy.render())
