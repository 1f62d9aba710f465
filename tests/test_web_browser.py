"""The live page in headless Chromium, loaded from file://: offline, quiet, and the same
physics, env and agents as Python.

- ``simulate`` against ``diffdrive_gym.simulate`` over the post's three experiments, both
  hub-force laws, d = 0 and d = 0.1: to 1e-9 m;
- ``episode`` against the Python loop with ``make_agent(name, env=env).act`` on the same
  env and reset options: actions to 1e-5 (open loop, PID, LQR, PPO), observations and
  rewards too, including the randomized env (its seeded draws, noise and latency) and the
  path task;
- no console error, every request a file:// URL of the site, a screenshot that shows the
  robot and the line, and a clock that keeps up with the wall.
"""

from __future__ import annotations

import io
import shutil
import time

import gymnasium as gym
import numpy as np
import pytest
from web_helpers import REQUIRED, browser, open_page, site  # noqa: F401 (fixtures)

from agents import make_agent
from diffdrive_gym import simulate
from diffdrive_gym.export.wasm import wasm_source
from diffdrive_gym.export.web import page_paths
from diffdrive_gym.render import palette
from diffdrive_gym.render.browser import console_errors, network_requests
from diffdrive_zoo.reproduce_post import EXPERIMENTS
from diffdrive_zoo.web import SITE_FILES

START = {"motor_constants": [1.0, 0.99], "initial_pose": [0.0, 0.3, 0.1]}


@pytest.fixture
def page(browser, site):  # noqa: F811
    open_page(browser, site / "index.html")
    return browser


def test_page_loads_offline_without_errors(page, site):  # noqa: F811
    page.execute_script("diffdrive.page.play()")
    time.sleep(1.0)
    assert console_errors(page) == []
    requested = network_requests(page)
    assert requested, "DevTools logged no request at all"
    assert all(url.startswith("file://") for url in requested), requested
    assert {url.rsplit("/", 1)[-1] for url in requested} == set(SITE_FILES)
    resources = page.execute_script(
        "return performance.getEntriesByType('navigation').concat("
        "performance.getEntriesByType('resource')).map(e => e.name).concat("
        "Array.from(document.scripts, s => s.src), "
        "Array.from(document.querySelectorAll('link'), l => l.href))")
    assert all(name.startswith("file://") for name in resources), resources


@pytest.mark.parametrize("hub_force", ["wheel", "post"])
@pytest.mark.parametrize("d", [0.0, 0.1])
def test_simulate_matches_python(page, hub_force, d):
    for experiment in EXPERIMENTS:
        params = experiment.params.replace(d=d)
        given = {name: getattr(params, name) for name in ("K1", "K2", "d")}
        js = page.execute_script("return diffdrive.simulate(arguments[0])", {
            "volts": list(experiment.voltages), "duration": experiment.t_final,
            "params": given, "hub_force": hub_force})
        python = simulate(experiment.voltages, experiment.t_final, params=params,
                          hub_force=hub_force, dt=0.05)
        states = np.array(js["states"])
        assert states.shape == python.states.shape
        np.testing.assert_allclose(js["t"], python.t, rtol=0, atol=1e-12)
        position = np.abs(states[:, :2] - python.states[:, :2]).max()
        assert position <= 1e-9, (experiment.name, hub_force, d, position)
        np.testing.assert_allclose(states, python.states, rtol=1e-9, atol=1e-9)


def test_simulate_takes_python_names_and_rejects_bad_input(page):
    post = page.execute_script(
        "return diffdrive.simulate({volts: [24, 24], duration: 1, hub_force: 'post'})")
    seed = page.execute_script(
        "return diffdrive.simulate({volts: [24, 24], duration: 1, hub_force: 'seed'})")
    assert post["states"] == seed["states"]  # the older spelling, as in Python
    for spec, words in (({"volts": [1], "duration": 1}, "volts"),
                        ({"volts": [1, 1], "duration": -1}, "duration"),
                        ({"volts": [1, 1], "duration": 1, "params": {"k2": 1}}, "no field"),
                        ({"volts": [1, 1], "duration": 1, "params": {"r": -1}}, "RobotParams.r"),
                        ({"volts": [1, 1], "duration": 1, "hub_force": "x"}, "hub_force")):
        message = page.execute_script(
            "try { diffdrive.simulate(arguments[0]); return null; } "
            "catch (error) { return error.message; }", spec)
        assert message is not None and words in message, (spec, message)
    message = page.execute_script(
        "try { diffdrive.episode({agent: 'sac'}); } catch (error) { return error.message; }")
    assert "unknown agent" in message


def python_episode(env_id, agent_name, options, steps, seed, kwargs):
    env = gym.make(env_id, **kwargs)
    agent = make_agent(agent_name, env=env)
    obs, info = env.reset(seed=seed, options=options)
    agent.reset()
    observations, actions, rewards, infos = [obs], [], [], [info]
    for _ in range(steps):
        action = agent.act(obs)
        obs, reward, terminated, truncated, info = env.step(action)
        observations.append(obs)
        actions.append(action)
        rewards.append(reward)
        infos.append(info)
        if terminated or truncated:
            break
    env.close()
    return np.array(observations), np.array(actions), np.array(rewards), infos


EPISODES = [
    *[("DiffDriveLine-v1", name, START, {}, 0, 200) for name in ("open_loop", "pid", "lqr",
                                                                  "ppo")],
    ("DiffDriveLine-v1", "lqr", {"motor_constants": [1.0, 0.95]},
     {"hub_force": "post", "params": {"d": 0.1}}, 1, 200),
    ("DiffDriveLine-v1", "pid", START, {"action_delay": 2, "v_ref": 1.5}, 0, 200),
    *[("DiffDriveLineRandomized-v1", name, {}, {}, 5, 400) for name in ("pid", "lqr", "ppo")],
    *[("DiffDrivePath-v0", name, {"path": "figure_eight", "motor_constants": [1.0, 0.99]},
       {}, 2, 400) for name in ("pid", "lqr", "ppo")],
    ("DiffDriveLine-v0", "ppo", {"motor_constants": [1.02, 0.97],
                                 "initial_pose": [0.0, -0.4, 0.2]}, {}, 0, 50),
]


@pytest.mark.parametrize("env_id, agent, options, kwargs, seed, steps", EPISODES,
                         ids=[f"{e[0]}-{e[1]}-{k}" for k, e in enumerate(EPISODES)])
def test_episode_matches_python_agents(page, env_id, agent, options, kwargs, seed, steps):
    js = page.execute_script("return diffdrive.episode(arguments[0])", {
        "env": env_id, "agent": agent, "options": options, "steps": steps, "seed": seed,
        "kwargs": kwargs})
    python_options = dict(options)
    if "path" in python_options:  # the page's named path: the same waypoints
        python_options["path"] = page_paths()[python_options["path"]]()
    observations, actions, rewards, infos = python_episode(env_id, agent, python_options,
                                                           steps, seed, kwargs)
    assert len(js["actions"]) == len(actions)
    assert np.abs(np.array(js["actions"]) - actions).max() <= 1e-5
    assert np.abs(np.array(js["observations"]) - observations).max() <= 1e-5
    assert np.abs(np.array(js["rewards"]) - rewards).max() <= 1e-5
    poses = np.array([info["pose"] for info in infos])
    assert np.abs(np.array([info["pose"] for info in js["infos"]]) - poses).max() <= 1e-5
    first = js["infos"][0]  # the seeded reset drew what numpy draws
    np.testing.assert_array_equal(first["motor_constants"], infos[0]["motor_constants"])
    np.testing.assert_array_equal(first["pose"], infos[0]["pose"])


def test_classical_agents_match_bit_for_bit(page):
    """The translated step and the ported agents do Python's arithmetic: on this machine
    the classical agents' episodes agree exactly (a libm of another machine may differ in
    the last bit)."""
    for name in ("pid", "lqr"):
        js = page.execute_script("return diffdrive.episode(arguments[0])", {
            "env": "DiffDriveLine-v1", "agent": name, "options": START, "steps": 100})
        _, actions, rewards, _ = python_episode("DiffDriveLine-v1", name, START, 100, 0, {})
        assert np.abs(np.array(js["actions"]) - actions).max() <= 1e-12
        assert np.abs(np.array(js["rewards"]) - rewards).max() <= 1e-12


def canvas_pixels(driver) -> np.ndarray:
    from PIL import Image

    png = driver.find_element("id", "world").screenshot_as_png
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)


def near(pixels: np.ndarray, colour, tolerance: int = 12) -> int:
    return int(np.sum(np.all(np.abs(pixels - np.array(colour)) <= tolerance, axis=-1)))


def test_screenshot_shows_robot_and_line(page, tmp_path):
    page.execute_script("for (let k = 0; k < 10; k++) diffdrive.page.stepOnce();"
                        "diffdrive.page.reset();")
    pixels = canvas_pixels(page)
    assert pixels.shape[0] > 300 and pixels.shape[1] > 500
    assert near(pixels, palette.LINE_COLOUR) > 500  # the line across the view
    assert near(pixels, palette.BODY_COLOUR) > 1000  # the robot's body
    assert near(pixels, palette.WHEEL_COLOUR, 20) > 50  # its wheels
    assert near(pixels, palette.BACKGROUND, 3) > 0.5 * pixels.shape[0] * pixels.shape[1]


def test_page_keeps_up_with_the_wall_clock(page):
    page.execute_script("diffdrive.page.play()")
    start = time.monotonic()
    time.sleep(2.0)
    stats = page.execute_script("return diffdrive.pageStats")
    wall = time.monotonic() - start
    assert 0.5 * wall <= stats["simTime"] <= wall + 0.5, (stats, wall)
    assert stats["headroom"] > 10  # simulated s per wall s spent simulating
    assert console_errors(page) == []


def test_controls_rebuild_the_env(page):
    page.execute_script("""
        const set = (id, value) => { const el = document.getElementById(id); el.value = value;
                                     el.dispatchEvent(new Event('change')); };
        set('env', 'DiffDrivePath-v0'); set('agent', 'ppo'); set('hub_force', 'post');
        set('latency', '1'); set('noise', '1');""")
    state = page.execute_script(
        "const s = diffdrive.page.state; for (let k = 0; k < 40; k++) diffdrive.page.stepOnce();"
        "return [s.env.id, s.env.hub_force, s.env.memory[0][s.env.kernels.MEM_DELAY],"
        " s.env.settings[0][s.env.kernels.SET_NOISE_ON], s.agent !== null, s.simTime]")
    assert state == ["DiffDrivePath-v0", "post", 1, 1, True, pytest.approx(2.0)]
    assert console_errors(page) == []


@pytest.fixture(scope="module")
def wasm_page(site):  # noqa: F811
    """The site with the WebAssembly model (the C header compiled by clang) beside it."""
    if shutil.which("clang") is None:
        message = "the WebAssembly route needs clang, lld and wasi-libc"
        if REQUIRED:
            pytest.fail(message + " (required here; .ci/run installs them)")
        pytest.skip(message + "; .ci/run installs them")
    (site / "wasm.js").write_text(wasm_source())
    html = (site / "index.html").read_text().replace(
        '<script src="page.js">', '<script src="wasm.js"></script>\n<script src="page.js">')
    (site / "wasm.html").write_text(html)
    return site / "wasm.html"


def test_wasm_route_matches_python_too(browser, wasm_page):  # noqa: F811
    """The measured alternative (the page ships the JavaScript route): the C header in
    WebAssembly gives the same trajectories and, as the env's model, the same episodes."""
    open_page(browser, wasm_page)
    for hub_force in ("wheel", "post"):
        for experiment in EXPERIMENTS:
            params = experiment.params.replace(d=0.1)
            js = browser.execute_script("return diffdrive.backends.wasm.simulate(arguments[0])", {
                "volts": list(experiment.voltages), "duration": experiment.t_final,
                "params": {"K2": params.K2, "d": 0.1}, "hub_force": hub_force})
            python = simulate(experiment.voltages, experiment.t_final, params=params,
                              hub_force=hub_force, dt=0.05)
            assert np.abs(np.array(js["states"])[:, :2] - python.states[:, :2]).max() <= 1e-9
    actions = browser.execute_script("""
        const env = new diffdrive.Env("DiffDriveLine-v1", {}, {model: "wasm"});
        const agent = diffdrive.makeAgent("lqr", env);
        let obs = env.reset({seed: 0, options: arguments[0]}).observation;
        agent.reset();
        const actions = [];
        for (let k = 0; k < 100; k++) {
            const a = agent.act(obs); actions.push(Array.from(a)); obs = env.step(a).observation;
        }
        return actions;""", START)
    _, python_actions, _, _ = python_episode("DiffDriveLine-v1", "lqr", START, 100, 0, {})
    assert np.abs(np.array(actions) - python_actions).max() <= 1e-5
    assert console_errors(browser) == []
