"""Recorded episodes (diffdrive_gym.render.replay): the recorders keep what the env did
(single env, vector env in every autoreset mode, the agents), JSON round-trips, and the
replay page and ``evaluate.py --html`` show the agents side by side in headless Chromium."""

from __future__ import annotations

import io
import time

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode
from web_helpers import browser, open_page  # noqa: F401 (fixture)

import diffdrive_gym  # noqa: F401 (registers the envs)
from agents import make_agent
from diffdrive_gym.render.browser import console_errors, network_requests
from diffdrive_gym.render.replay import (
    EpisodeRecord,
    RecordEpisodes,
    RecordVectorEpisodes,
    load_episodes,
    record_episode,
    save_episodes,
    write_replay,
)

POST = {"motor_constants": (1.0, 0.99), "initial_pose": (0.0, 0.0, 0.0)}


def test_recorder_keeps_what_the_env_did():
    env = RecordEpisodes(gym.make("DiffDriveLine-v1", max_episode_steps=30), label="lqr")
    agent = make_agent("lqr", env=env)
    env.case = "post"
    obs, info = env.reset(seed=0, options=POST)
    agent.reset()
    poses, errors, rewards, actions = [info["pose"]], [info["cross_track_error"]], [], []
    done = False
    while not done:
        action = agent.act(obs)
        obs, reward, terminated, truncated, info = env.step(action)
        done = terminated or truncated
        poses.append(info["pose"])
        errors.append(info["cross_track_error"])
        rewards.append(reward)
        actions.append(action)
    record, = env.episodes
    assert (record.label, record.case, record.env_id, record.n_steps) == (
        "lqr", "post", "DiffDriveLine-v1", 30)
    assert record.truncated and not record.terminated
    np.testing.assert_array_equal(record.poses, poses)
    np.testing.assert_array_equal(record.cross_track_errors, errors)
    np.testing.assert_array_equal(record.rewards, rewards)
    np.testing.assert_array_equal(record.actions, np.clip(actions, -1, 1))
    np.testing.assert_allclose(record.t[-1], 30 * 0.05)
    assert record.drawing == [{"shape": "line", "point": [0.0, 0.0], "heading": 0.0}]
    wheels = env.unwrapped.batch.states[0, 3:5]
    np.testing.assert_array_equal(record.wheel_angles[-1], wheels)


def test_record_episode_runs_an_agent_and_round_trips(tmp_path):
    env = gym.make("DiffDrivePath-v0")
    agent = make_agent("pid", env=env)
    record = record_episode(env, agent, seed=3, case="random path", max_steps=25)
    assert (record.label, record.n_steps) == ("pid", 25)
    assert not (record.terminated or record.truncated)  # cut short by max_steps
    assert record.drawing[0]["shape"] == "polyline"
    path = save_episodes(tmp_path / "episodes.json", [record])
    again, = load_episodes(path)
    for name in ("poses", "wheel_angles", "actions", "cross_track_errors", "rewards"):
        np.testing.assert_array_equal(getattr(again, name), getattr(record, name))
    assert again.drawing == record.drawing
    broken = record.to_json()
    broken["poses"] = broken["poses"][:-1]
    with pytest.raises(ValueError, match=r"poses must have shape \(26, 3\) for 25 steps"):
        EpisodeRecord.from_json(broken)


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
def test_vector_recorder_splits_every_sub_env_s_episodes(mode):
    venv = RecordVectorEpisodes(gym.make_vec("DiffDriveLine-v1", num_envs=3,
                                             vectorization_mode="vector_entry_point",
                                             max_episode_steps=12, autoreset_mode=mode),
                                label="open")
    single = [gym.make("DiffDriveLine-v1", max_episode_steps=12) for _ in range(3)]
    venv.reset(seed=10)
    firsts = [env.reset(seed=10 + j)[1]["pose"] for j, env in enumerate(single)]
    actions = np.full((3, 2), 0.5, dtype=np.float32)
    for _ in range(30):
        venv.step(actions)
    venv.close()
    finished = [r for r in venv.episodes if r.truncated]
    assert len(finished) >= 6 and all(r.n_steps == 12 for r in finished)
    for j in range(3):  # each sub-env's first episode is the single env's with its seed
        np.testing.assert_array_equal(venv.episodes[j].poses[0], firsts[j])
        for _ in range(12):
            *_, info = single[j].step(actions[j])
        np.testing.assert_array_equal(venv.episodes[j].poses[-1], info["pose"])


def test_replay_page_shows_the_agents_side_by_side(browser, tmp_path):  # noqa: F811
    env = gym.make("DiffDriveLine-v1", max_episode_steps=60)
    records = [record_episode(env, make_agent(name, env=env), seed=0, case=case,
                              options=options)
               for case, options in (("post", POST), ("offset", {"initial_pose": (0, 0.4, 0)}))
               for name in ("open_loop", "pid", "lqr")]
    write_replay(tmp_path / "replay", records, title="three agents")
    open_page(browser, tmp_path / "replay" / "index.html")
    page = browser.execute_script("const r = diffdrive.replayPage; return [r.cases, "
                                  "r.state.panels.map(p => p.episode.label), "
                                  "document.getElementById('time').max, document.title]")
    assert page == [["post", "offset"], ["open_loop", "pid", "lqr"], "60", "three agents"]
    browser.execute_script("const t = document.getElementById('time'); t.value = 40; "
                           "t.dispatchEvent(new Event('input'));")
    caption = browser.execute_script(
        "return diffdrive.replayPage.state.panels[0].caption.textContent")
    # the task's readout rows (its cross-track error, m, "+.3f") at the slider's step
    assert f"cross-track {records[0].cross_track_errors[40]:+.3f} m" in caption
    browser.execute_script("document.getElementById('play').click()")
    time.sleep(0.6)
    assert browser.execute_script("return diffdrive.replayPage.state.step") > 40
    assert console_errors(browser) == []
    assert all(url.startswith("file://") for url in network_requests(browser))


GOALS = {"ahead": (2.0, 1.0, 1.57), "behind": (-1.5, 0.5, 0.0)}


def test_parking_records_keep_the_goal_readout_and_success(tmp_path):
    env = gym.make("DiffDriveParking-v0")
    agent = make_agent("move_to_pose", env=env)
    record = record_episode(env, agent, seed=0, case="ahead",
                            options={"goal": GOALS["ahead"], "motor_constants": (1.0, 0.95)})
    assert record.drawing == [{"shape": "pose", "pose": list(GOALS["ahead"]), "radius": 0.05}]
    assert record.terminated and record.success is True
    assert [row["label"] for row in record.readout] == ["to goal", "heading", "speed"]
    info = env.unwrapped.batch.infos(0)
    np.testing.assert_allclose(record.readings[-1], [info["distance_to_goal"],
                                                     np.degrees(info["heading_error"]),
                                                     info["speed"]], rtol=1e-12)
    assert np.all(np.isnan(record.cross_track_errors))  # the task has none
    assert "mean_abs_cte_m" not in record.summary()
    again, = load_episodes(save_episodes(tmp_path / "park.json", [record]))
    np.testing.assert_array_equal(again.readings, record.readings)
    assert (again.readout, again.success) == (record.readout, True)


def test_parking_replay_draws_the_goal(browser, tmp_path):  # noqa: F811
    from PIL import Image

    from diffdrive_gym.render import palette

    env = gym.make("DiffDriveParking-v0")
    records = [record_episode(env, make_agent("move_to_pose", env=env), seed=0, case=case,
                              options={"goal": goal, "motor_constants": (1.05, 0.95)})
               for case, goal in GOALS.items()]
    write_replay(tmp_path / "replay", records, title="parking")
    open_page(browser, tmp_path / "replay" / "index.html")
    caption = browser.execute_script(
        "return diffdrive.replayPage.state.panels[0].caption.textContent")
    assert "to goal 2.236 m" in caption  # sqrt(2^2 + 1^2) from the origin at step 0
    canvas = browser.find_element("css selector", "#panels canvas")
    pixels = np.asarray(Image.open(io.BytesIO(canvas.screenshot_as_png)).convert("RGB"))
    goal = np.all(np.abs(pixels.astype(int) - np.array(palette.GOAL_COLOUR)) <= 12, axis=-1)
    assert goal.sum() > 100  # the goal's ring, dot and arrow
    browser.execute_script("const t = document.getElementById('time'); t.value = t.max; "
                           "t.dispatchEvent(new Event('input'));")
    caption = browser.execute_script(
        "return diffdrive.replayPage.state.panels[0].caption.textContent")
    assert caption.endswith("(success)")
    assert console_errors(browser) == []


def test_evaluate_html_writes_the_evaluation_set_as_one_page(browser, tmp_path):  # noqa: F811
    from diffdrive_zoo.evaluate import main

    assert main(["--agents", "pid", "lqr", "--episodes", "1", "--no-plots", "--html",
                 "--out", str(tmp_path)]) == 0
    open_page(browser, tmp_path / "replay" / "index.html")
    cases, labels = browser.execute_script(
        "const r = diffdrive.replayPage; return [r.cases, "
        "r.state.panels.map(p => p.episode.label)]")
    assert cases == ["post K2=0.99", "random 0"] and labels == ["pid", "lqr"]
    assert console_errors(browser) == []


def test_web_program_refuses_a_file_for_out(tmp_path, capsys):
    from diffdrive_zoo import PROGRAMS
    from diffdrive_zoo.web import main

    assert PROGRAMS["web"] == "diffdrive_zoo.web"
    target = tmp_path / "file"
    target.write_text("")
    assert main(["--out", str(target)]) == 2
    assert "is not a directory" in capsys.readouterr().err
