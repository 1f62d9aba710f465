"""The parking task on the live page, in headless Chromium from file://: the same goal
env and the same move_to_pose as Python.

- ``episode`` on ``DiffDriveParking-v0`` against the Python loop on the same env and reset
  options (goals given and drawn from the seed, mismatched motors, both hub-force laws,
  d = 0.1): observations (the Dict flattened as ``FlattenObservation`` does) and rewards to
  1e-9, ``make_agent("move_to_pose", env=env).act`` to 1e-5, ``is_success`` and the goal's
  drawing as Python's;
- the page: the goal drawn in ``palette.GOAL_COLOUR`` beside the robot, set by a click,
  the task's own readout (distance and heading to the goal), success shown, no PPO for the
  parking task until a policy is shipped, bad input refused by name.
"""

from __future__ import annotations

import io

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.spaces import flatten
from gymnasium.wrappers import FlattenObservation
from web_helpers import browser, open_page, site  # noqa: F401 (fixtures)

from agents import make_agent
from diffdrive_gym.render import palette
from diffdrive_gym.render.browser import console_errors
from diffdrive_gym.render.web import drawing_shapes

ENV_ID = "DiffDriveParking-v0"
RUNS = [  # (options, kwargs, seed)
    ({"goal": [2.0, 1.0, 1.57], "initial_pose": [0.0, 0.0, 0.0],
      "motor_constants": [1.0, 0.95]}, {}, 0),
    ({"goal": [-1.5, 0.5, 0.0], "initial_pose": [0.0, 0.0, 0.3],
      "motor_constants": [1.08, 0.92]}, {}, 0),  # behind: backwards
    ({"goal": [3.0, -2.0, -2.5], "motor_constants": [0.9, 1.1]},
     {"hub_force": "post", "params": {"d": 0.1}}, 3),
    ({"motor_constants": [0.93, 1.04]}, {}, 7),  # the goal and start drawn from the seed
    ({}, {}, 11),  # everything drawn, K too
]


@pytest.fixture
def page(browser, site):  # noqa: F811
    open_page(browser, site / "index.html")
    return browser


def python_episode(options, kwargs, seed, steps=400):
    env = gym.make(ENV_ID, **kwargs)
    agent = make_agent("move_to_pose", env=env)
    obs, info = env.reset(seed=seed, options=options)
    agent.reset()
    observations, actions, rewards, infos = [flatten(env.observation_space, obs)], [], [], [info]
    for _ in range(steps):
        action = agent.act(obs)
        obs, reward, terminated, truncated, info = env.step(action)
        observations.append(flatten(env.observation_space, obs))
        actions.append(action)
        rewards.append(reward)
        infos.append(info)
        if terminated or truncated:
            break
    goal = env.unwrapped.batch.geometry[0].copy()
    drawing = drawing_shapes(env.unwrapped.task.shapes(goal))
    env.close()
    return np.array(observations), np.array(actions), np.array(rewards), infos, drawing


@pytest.mark.parametrize("options, kwargs, seed", RUNS, ids=[f"run{k}" for k in range(len(RUNS))])
def test_parking_episode_matches_python(page, options, kwargs, seed):
    js = page.execute_script(
        "const out = diffdrive.episode(arguments[0]);"
        "const env = new diffdrive.Env(arguments[0].env, arguments[0].kwargs);"
        "env.reset({seed: arguments[0].seed, options: arguments[0].options});"
        "out.drawing = env.drawing; return out;",
        {"env": ENV_ID, "agent": "move_to_pose", "options": options, "steps": 400,
         "seed": seed, "kwargs": kwargs})
    observations, actions, rewards, infos, drawing = python_episode(options, kwargs, seed)
    assert len(js["actions"]) == len(actions)
    assert np.abs(np.array(js["observations"]) - observations).max() <= 1e-9
    assert np.abs(np.array(js["rewards"]) - rewards).max() <= 1e-9
    assert np.abs(np.array(js["actions"]) - actions).max() <= 1e-5
    assert [info["is_success"] for info in js["infos"]] == [info["is_success"] for info in infos]
    assert js["terminated"] and js["infos"][-1]["is_success"]  # move_to_pose parks each
    assert js["drawing"] == drawing  # the goal drawn (or given) is Python's, as Python draws it
    assert js["observation_groups"] == [["achieved_goal", 0, 6], ["desired_goal", 6, 12],
                                        ["observation", 12, 20]]


def test_episode_observations_are_flatten_observation_s(page):
    """The order ``episode`` flattens the Dict in is Gymnasium's own wrapper's."""
    options = RUNS[0][0]
    js = page.execute_script("return diffdrive.episode(arguments[0])", {
        "env": ENV_ID, "agent": "move_to_pose", "options": options, "steps": 5})
    env = FlattenObservation(gym.make(ENV_ID))
    obs, _ = env.reset(seed=0, options=options)
    np.testing.assert_array_equal(js["observations"][0], obs)


def test_env_step_returns_the_dict_and_bad_input_is_refused(page):
    parts = page.execute_script(
        "const env = new diffdrive.Env('DiffDriveParking-v0');"
        "const first = env.reset({seed: 0, options: {goal: [1, 2, 0.5]}});"
        "const o = env.step([0.1, 0.2]).observation;"
        "return [Object.keys(first.observation).sort(), Array.from(o.desired_goal),"
        " 'is_success' in first.info]")
    assert parts[0] == ["achieved_goal", "desired_goal", "observation"]
    np.testing.assert_allclose(parts[1][:2], [0.2, 0.4], rtol=1e-6)
    assert parts[2]
    for script, words in (
            ("new diffdrive.Env('DiffDriveParking-v0').reset({options: {goal: [1, 2]}})",
             'options["goal"] must be 3 finite numbers'),
            ("new diffdrive.Env('DiffDriveParking-v0', {v_ref: 1.5})", "unknown keyword"),
            ("diffdrive.episode({env: 'DiffDriveParking-v0', agent: 'lqr'})",
             "no lqr agent"),
            ("diffdrive.episode({env: 'DiffDriveParking-v0', agent: 'ppo'})",
             "no ppo agent")):
        message = page.execute_script(
            f"try {{ {script}; return null; }} catch (error) {{ return error.message; }}")
        assert message is not None and words in message, (script, message)
    assert page.execute_script("return diffdrive.agentNamesFor('DiffDriveParking-v0')") == [
        "move_to_pose"]  # no PPO until a parking policy is shipped
    assert console_errors(page) == []


def choose_parking(page):
    page.execute_script(
        "const el = document.getElementById('env'); el.value = 'DiffDriveParking-v0';"
        "el.dispatchEvent(new Event('change'));")


def test_screenshot_shows_the_goal_and_the_robot(page):
    from PIL import Image

    choose_parking(page)
    png = page.find_element("id", "world").screenshot_as_png
    pixels = np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)

    def near(colour, tolerance=12):
        return int(np.sum(np.all(np.abs(pixels - np.array(colour)) <= tolerance, axis=-1)))

    assert near(palette.GOAL_COLOUR) > 80  # the goal's ring, dot and arrow (122 here)
    assert near(palette.BODY_COLOUR) > 1000  # the robot's body
    assert near(palette.WHEEL_COLOUR, 20) > 50
    assert console_errors(page) == []


def test_page_shows_the_task_readout_and_success(page):
    choose_parking(page)
    rows = page.execute_script(
        "return [document.getElementById('readout').textContent,"
        " Array.from(document.querySelectorAll('#plots canvas'), c => c.id),"
        " document.getElementById('goal-row').style.display,"
        " document.getElementById('v_ref').disabled]")
    assert "to goal    2.119 m" in rows[0]  # from the start (0, 0.3) to the goal (2, 1)
    assert "cross-track" not in rows[0]
    assert rows[1] == ["plot-distance_to_goal", "plot-heading_error", "plot-speed"]
    assert rows[2] == "" and rows[3] is True
    done = page.execute_script(
        "for (let k = 0; k < 400 && diffdrive.page.stepOnce(); k++) {}"
        "diffdrive.page.render(1);"
        "return [diffdrive.pageStats, document.getElementById('status').textContent,"
        " document.getElementById('status').style.color]")
    stats, status, colour = done
    assert stats["success"] and status.startswith("success: parked after")
    assert colour == "rgb({}, {}, {})".format(*palette.GOAL_COLOUR)
    assert console_errors(page) == []


def test_a_click_sets_the_goal(page):
    choose_parking(page)
    goal = page.execute_script("""
        const canvas = document.getElementById('world'), box = canvas.getBoundingClientRect();
        const v = diffdrive.page.state.view;  // 1 m right of, 2 m below the view's centre
        const x = box.left + (canvas.width / 2 + v.scale) * box.width / canvas.width;
        const y = box.top + (canvas.height / 2 + 2 * v.scale) * box.height / canvas.height;
        canvas.dispatchEvent(new MouseEvent('click', {clientX: x, clientY: y, bubbles: true}));
        const env = diffdrive.page.state.env;
        return [Array.from(env.geometryRows[0]), v.centre, env.drawing];""")
    row, centre, drawing = goal
    np.testing.assert_allclose(row[:2], [centre[0] + 1.0, centre[1] - 2.0], atol=0.01)
    assert row[2] == pytest.approx(1.57)  # the heading input kept
    assert drawing[0]["shape"] == "pose" and drawing[0]["pose"] == row
    assert console_errors(page) == []
