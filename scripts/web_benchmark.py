"""Measure the browser page in headless Chromium: frame rate, headroom, the two model routes.

    python scripts/web_benchmark.py [--json out.json] [--screenshot docs/img/web.png]
                                    [--fidelity]

Writes the live page (``diffdrive_zoo.web.write_site``) and, if clang can target
WebAssembly, the compiled C header beside it (``diffdrive_gym.export.wasm``), then reports
(medians over repeats, same run):

- ``page``: frames per second and the page's own headroom reading (simulated s per wall s
  spent in act + step) while it plays at 1x and at 32x, LQR on DiffDriveLine-v1, and at
  1x move_to_pose on DiffDriveParking-v0 (a goal 9 m away, so it is still driving);
- ``loop``: headroom of ``agent.act`` + ``env.step`` in a tight loop, per agent (and
  move_to_pose on the parking task);
- ``routes``: ``simulate()`` of the post's 30 s circle with the JavaScript model (sympy's
  JavaScript printer) and with the WebAssembly one (the C header), ms per run and the
  largest |x, y| difference from Python's ``simulate()`` over the post's three
  experiments, both laws, d = 0 and 0.1; and the env step with each model, us per step;
- ``size``: bytes of the site;
- ``fidelity`` (``--fidelity``): the largest |difference| of the page's episodes
  (``diffdrive.episode``) from the Python loop with ``make_agent(name, env=env)``.

``--screenshot PATH`` also saves the page after a few seconds of LQR (the README's image).
"""

from __future__ import annotations

import argparse
import json
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from diffdrive_gym import simulate
from diffdrive_gym.render.browser import chromium, console_errors
from diffdrive_zoo.reproduce_post import EXPERIMENTS
from diffdrive_zoo.web import write_site

REPEATS = 7


def build(directory: Path) -> bool:
    """The site in ``directory`` plus ``bench.html`` (the page with the wasm route, if
    clang can build it). Returns whether the wasm route is there."""
    write_site(directory)
    html = (directory / "index.html").read_text()
    try:
        from diffdrive_gym.export.wasm import wasm_source

        (directory / "wasm.js").write_text(wasm_source())
        html = html.replace('<script src="page.js">', '<script src="wasm.js"></script>\n'
                                                       '<script src="page.js">')
        wasm = True
    except ValueError as error:
        print(f"no WebAssembly route: {error}", file=sys.stderr)
        wasm = False
    (directory / "bench.html").write_text(html)
    return wasm


PARKING_GOAL = (8.0, 4.0, 3.0)
"""m, m, rad: the goal of the parking measurements (about 5 s away at 2 m/s)."""


def page_rates(driver, speed: str, seconds: float,
               env_id: str = "DiffDriveLine-v1") -> dict[str, float]:
    """Frame rate and headroom readings once a second while the page plays ``env_id``."""
    driver.execute_script("""
        const [envId, speedValue, goal] = arguments;
        const set = (id, value) => { const el = document.getElementById(id); el.value = value;
                                     el.dispatchEvent(new Event('change')); };
        if (document.getElementById('env').value !== envId) set('env', envId);
        ['goal_x', 'goal_y', 'goal_theta'].forEach((id, k) => {
            document.getElementById(id).value = String(goal[k]); });
        document.getElementById('speed').value = speedValue;
        diffdrive.page.reset(); diffdrive.page.play();""", env_id, speed, list(PARKING_GOAL))
    fps, headroom = [], []
    for _ in range(int(seconds)):
        time.sleep(1.0)
        stats = driver.execute_script("return diffdrive.pageStats")
        fps.append(stats["fps"])
        headroom.append(stats["headroom"])
    sim = driver.execute_script("return diffdrive.pageStats.simTime")
    driver.execute_script("diffdrive.page.pause()")
    return {"fps_median": statistics.median(fps[1:]), "fps_min": min(fps[1:]),
            "headroom_median": statistics.median(headroom[1:]), "sim_time_s": sim,
            "wall_s": seconds}


LOOP = """
const [agentName, steps, repeats, envId, options] = arguments;
const env = new diffdrive.Env(envId);
const agent = diffdrive.makeAgent(agentName, env);
const times = [];
for (let r = 0; r < repeats; r++) {
    let obs = env.reset({seed: 0, options}).observation;
    agent.reset();
    const t0 = performance.now();
    for (let k = 0; k < steps; k++) {
        const result = env.step(agent.act(obs));
        obs = result.observation;
        if (result.terminated || result.truncated) {
            obs = env.reset({seed: 0, options}).observation; agent.reset();
        }
    }
    times.push((performance.now() - t0) / steps);
}
times.sort((a, b) => a - b);
return [times[Math.floor(repeats / 2)], env.n_substeps];
"""


LOOPS = [(name, "DiffDriveLine-v1", {"motor_constants": [1.0, 0.99],
                                      "initial_pose": [0, 0.3, 0.1]})
         for name in ("open_loop", "pid", "lqr", "ppo")] + [
    ("move_to_pose", "DiffDriveParking-v0", {"motor_constants": [1.0, 0.99],
                                             "goal": list(PARKING_GOAL)})]


def loop_headroom(driver) -> dict[str, dict[str, float]]:
    out = {}
    for name, env_id, options in LOOPS:
        driver.execute_script(LOOP, name, 400, 3, env_id, options)  # warm-up (the JIT)
        ms, substeps = driver.execute_script(LOOP, name, 400, REPEATS, env_id, options)
        key = f"{env_id} {name}"
        key = key if key not in out else f"{key} {sum(k.startswith(key) for k in out) + 1}"
        out[key] = {"ms_per_step": ms, "headroom": 0.05 / (ms / 1000),
                                   "substeps": substeps}
    return out


SIMULATE = """
const [routes, spec, repeats] = arguments;
const functions = {js: diffdrive.simulate,
                   wasm: diffdrive.backends && diffdrive.backends.wasm.simulate};
const times = Object.fromEntries(routes.map((r) => [r, []]));
for (const r of routes) for (let i = 0; i < 20; i++) functions[r](spec);  // warm-up
for (let k = 0; k < repeats; k++) {
    for (const r of routes) {  // interleaved: the same conditions for both
        const t0 = performance.now();
        for (let i = 0; i < 10; i++) functions[r](spec);
        times[r].push((performance.now() - t0) / 10);
    }
}
const median = (v) => v.sort((a, b) => a - b)[Math.floor(v.length / 2)];
return Object.fromEntries(routes.map((r) => [r, median(times[r])]));
"""

ENV_STEP = """
const [routes, repeats] = arguments;
const envs = Object.fromEntries(routes.map((r) => [r, new diffdrive.Env("DiffDriveLine-v1", {},
                                                                       {model: r})]));
const a = new Float32Array([0.6, 0.55]);
const options = {motor_constants: [1, 0.99], initial_pose: [0, 0.3, 0.1]};
const times = Object.fromEntries(routes.map((r) => [r, []]));
for (let k = -3; k < repeats; k++) {
    for (const r of routes) {
        envs[r].reset({seed: 0, options});
        const t0 = performance.now();
        for (let i = 0; i < 380; i++) envs[r].step(a);
        if (k >= 0) times[r].push((performance.now() - t0) / 380);
    }
}
const median = (v) => v.sort((x, y) => x - y)[Math.floor(v.length / 2)];
return Object.fromEntries(routes.map((r) => [r, [median(times[r]), Array.from(envs[r].state)]]));
"""


def routes(driver, wasm: bool) -> dict[str, dict[str, float]]:
    circle = {"volts": [24, 20], "duration": 30, "params": {"d": 0.1}, "hub_force": "wheel"}
    names = ["js", "wasm"] if wasm else ["js"]
    simulate_ms = driver.execute_script(SIMULATE, names, circle, REPEATS)
    steps = driver.execute_script(ENV_STEP, names, REPEATS)
    out = {}
    for route in names:
        call = "diffdrive.backends.wasm.simulate" if route == "wasm" else "diffdrive.simulate"
        worst = 0.0
        for law in ("wheel", "post"):
            for d in (0.0, 0.1):
                for experiment in EXPERIMENTS:
                    params = experiment.params.replace(d=d)
                    js = driver.execute_script(f"return {call}(arguments[0])", {
                        "volts": list(experiment.voltages), "duration": experiment.t_final,
                        "params": {"K1": params.K1, "K2": params.K2, "d": d},
                        "hub_force": law})
                    python = simulate(experiment.voltages, experiment.t_final, params=params,
                                      hub_force=law, dt=0.05)
                    worst = max(worst, float(np.abs(np.array(js["states"])[:, :2]
                                                    - python.states[:, :2]).max()))
        out[route] = {"simulate_circle_30s_ms": simulate_ms[route],
                      "max_position_error_m": worst, "env_step_us": 1000 * steps[route][0],
                      "env_state_after_19_s": steps[route][1][:3]}
    return out


FIDELITY_EPISODES = [
    *[("DiffDriveLine-v1", name, {"motor_constants": [1.0, 0.99],
                                  "initial_pose": [0.0, 0.3, 0.1]}, {}, 0, 200)
      for name in ("open_loop", "pid", "lqr", "ppo")],
    *[("DiffDriveLineRandomized-v1", name, {}, {}, 5, 400) for name in ("pid", "lqr", "ppo")],
    *[("DiffDrivePath-v0", name, {"path": "figure_eight", "motor_constants": [1.0, 0.99]},
       {}, 2, 400) for name in ("pid", "lqr", "ppo")],
    ("DiffDriveLine-v0", "ppo", {"motor_constants": [1.02, 0.97],
                                 "initial_pose": [0.0, -0.4, 0.2]}, {}, 0, 400),
    ("DiffDriveParking-v0", "move_to_pose", {"goal": [2.0, 1.0, 1.57],
                                             "motor_constants": [1.0, 0.95]}, {}, 0, 400),
    ("DiffDriveParking-v0", "move_to_pose", {"goal": [-1.5, 0.5, 0.0],
                                             "motor_constants": [1.08, 0.92]}, {}, 0, 400),
    ("DiffDriveParking-v0", "move_to_pose", {"motor_constants": [0.93, 1.04]},
     {"hub_force": "post", "params": {"d": 0.1}}, 7, 400),
]
"""The episodes of tests/test_web_browser.py (the v0 PPO over 400 steps here, not 50) and
of tests/test_web_parking.py (a goal env's Dict compared flattened, as ``episode`` gives
it)."""


def fidelity(driver) -> dict[str, dict[str, float]]:
    """Largest |difference| of the page's episodes from the Python loop with the agent."""
    import gymnasium as gym

    from agents import make_agent
    from diffdrive_gym.export.web import page_paths

    out = {}
    for env_id, name, options, kwargs, seed, steps in FIDELITY_EPISODES:
        js = driver.execute_script("return diffdrive.episode(arguments[0])", {
            "env": env_id, "agent": name, "options": options, "steps": steps, "seed": seed,
            "kwargs": kwargs})
        python_options = dict(options)
        if "path" in python_options:
            python_options["path"] = page_paths()[python_options["path"]]()
        env = gym.make(env_id, **kwargs)
        agent = make_agent(name, env=env)
        space = env.observation_space

        def flat(o, space=space):  # a goal env's Dict as episode() flattens it
            return gym.spaces.flatten(space, o) if isinstance(space, gym.spaces.Dict) else o

        obs, _ = env.reset(seed=seed, options=python_options)
        agent.reset()
        observations, actions, rewards = [flat(obs)], [], []
        for _ in range(len(js["actions"])):
            action = agent.act(obs)
            obs, reward, *_ = env.step(action)
            observations.append(flat(obs))
            actions.append(action)
            rewards.append(reward)
        key = f"{env_id} {name}"
        key = key if key not in out else f"{key} {sum(k.startswith(key) for k in out) + 1}"
        out[key] = {
            "steps": len(actions),
            "actions": float(np.abs(np.array(js["actions"]) - actions).max()),
            "observations": float(np.abs(np.array(js["observations"]) - observations).max()),
            "rewards": float(np.abs(np.array(js["rewards"]) - rewards).max())}
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", type=Path, default=None)
    parser.add_argument("--screenshot", type=Path, default=None)
    parser.add_argument("--seconds", type=float, default=6.0, help="per page measurement")
    parser.add_argument("--fidelity", action="store_true",
                        help="also compare the page's episodes with Python's")
    args = parser.parse_args(argv)
    directory = Path(tempfile.mkdtemp(prefix="diffdrive-web-"))
    try:
        wasm = build(directory)
        size = sum(p.stat().st_size for p in directory.iterdir()
                   if p.name not in ("bench.html", "wasm.js"))
        results: dict = {"size": {"site_bytes": size}}
        with chromium(1280, 1000) as driver:
            driver.get((directory / "bench.html").as_uri())
            time.sleep(0.5)
            results["page"] = {speed: page_rates(driver, speed, args.seconds)
                               for speed in ("1", "32")}
            results["page"]["parking 1"] = page_rates(driver, "1", min(args.seconds, 4.0),
                                                      "DiffDriveParking-v0")
            results["loop"] = loop_headroom(driver)
            results["routes"] = routes(driver, wasm)
            if args.fidelity:
                results["fidelity"] = fidelity(driver)
            if args.screenshot:
                driver.get((directory / "index.html").as_uri())
                driver.execute_script("diffdrive.page.play()")
                time.sleep(3.5)
                driver.execute_script("diffdrive.page.pause()")
                args.screenshot.parent.mkdir(parents=True, exist_ok=True)
                driver.save_screenshot(str(args.screenshot))
                print(f"wrote {args.screenshot}")
            errors = console_errors(driver)
        if errors:
            print(f"console errors: {errors}", file=sys.stderr)
            return 1
    finally:
        shutil.rmtree(directory, ignore_errors=True)
    print(json.dumps(results, indent=2))
    if args.json:
        args.json.write_text(json.dumps(results, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
