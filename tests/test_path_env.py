"""DiffDrivePath-v0: the physics, the client contract, bad input, and the agents on it.

- Physics unchanged: a path episode's robot trajectory is ``simulate()``'s with the same
  voltages (the path only changes what is measured, never the dynamics).
- Contract, as the line env's (``test_clients.py``): Gymnasium's checker silent with
  warnings as errors, native == SyncVectorEnv bitwise over many episode ends in every
  autoreset mode, seeding independent of history, pickling mid-episode.
- Bad input: waypoints and ``max_curvature`` rejected with a ValueError naming the option
  and the rule.
- Agents: pid, lqr, pure_pursuit and ppo complete a subset of the path evaluation set
  (``scripts/evaluate.py --task path``) without termination; the classical ones hold the
  circle to a steady RMS cross-track error <= 2 cm. open_loop is excluded: with no
  feedback it cannot follow a path (it drives straight and leaves any curve).
"""

from __future__ import annotations

import pickle

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode
from test_clients import assert_infos_equal, random_actions, run_episode_ends

import diffdrive_gym  # noqa: F401  (registers the env ids)
from agents import make_agent
from diffdrive_gym import RobotParams, simulate
from diffdrive_gym.tasks.path import geometry as paths
from diffdrive_zoo import evaluate

ENV_ID = "DiffDrivePath-v0"
SHORT = dict(max_cross_track=0.4, start_offset=0.3, max_heading_error=0.8, start_heading=0.3)
MAX_STEPS = 25
N_ENVS = 3
N_STEPS = 90
MODES = (AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP, AutoresetMode.DISABLED)
CIRCLE = paths.circle_waypoints(5.0)
FEEDFORWARD_MAX_ERROR = 0.005  # m


# ------------------------------------------------------------------ physics unchanged


@pytest.mark.parametrize("path", [None, CIRCLE], ids=["random path", "circle"])
@pytest.mark.parametrize("action", [(0.625, 0.5), (1.0, 1.0)])
def test_path_episode_trajectory_equals_simulate(path, action) -> None:
    """K = (1, 0.99), pose (0, 0, 0), constant action a: the path env's state after k
    steps is simulate((24 a1, 24 a2), ...) at t = 0.05 k, to 1e-9."""
    env = gym.make(ENV_ID, max_cross_track=50.0, max_heading_error=4.0)
    raw = env.unwrapped
    options = {"motor_constants": (1.0, 0.99), "initial_pose": (0.0, 0.0, 0.0)}
    if path is not None:
        options["path"] = path
    raw.reset(seed=0, options=options)
    n_sub = raw.batch.n_substeps
    n_steps = 100  # 5 s
    traj = simulate((action[0] * 24.0, action[1] * 24.0), n_steps * 0.05,
                    params=RobotParams(K2=0.99), dt=0.05 / n_sub)
    for k in range(1, n_steps + 1):
        _, _, terminated, _, info = raw.step(np.array(action, np.float32))
        assert not terminated
        expected = traj.states[k * n_sub]
        np.testing.assert_allclose(raw.batch.states[0], expected, rtol=0, atol=1e-9,
                                   err_msg=f"step {k}")
        np.testing.assert_allclose(info["pose"], expected[:3], rtol=0, atol=1e-9)
    env.close()


# ------------------------------------------------------------------ contract


# Gymnasium's and SB3's checkers run on every registered id (tests/test_env_contract.py)
# and with rendering on DiffDrivePath-v1 (tests/test_env_render.py).


def make_vector(mode: str, autoreset_mode: AutoresetMode) -> gym.vector.VectorEnv:
    kwargs = {**SHORT, "max_episode_steps": MAX_STEPS}
    if mode == "vector_entry_point":
        return gym.make_vec(ENV_ID, N_ENVS, vectorization_mode=mode,
                            autoreset_mode=autoreset_mode, **kwargs)
    return gym.make_vec(ENV_ID, N_ENVS, vectorization_mode=mode,
                        vector_kwargs={"autoreset_mode": autoreset_mode}, **kwargs)


@pytest.mark.parametrize("autoreset_mode", MODES, ids=lambda m: m.name)
def test_native_equals_sync_bitwise(autoreset_mode) -> None:
    """obs, rewards, flags and infos of the native vector env equal SyncVectorEnv's over
    many episode ends (new random paths at every reset)."""
    actions = random_actions(N_STEPS, N_ENVS)
    envs = {mode: make_vector(mode, autoreset_mode) for mode in ("vector_entry_point", "sync")}
    runs = {mode: run_episode_ends(env, actions, autoreset_mode) for mode, env in envs.items()}
    n_done = 0
    try:
        for t, (ours, sync) in enumerate(zip(*runs.values(), strict=True)):
            where = f"{autoreset_mode.name} item {t}"
            np.testing.assert_array_equal(ours[0], sync[0], err_msg=f"{where}: obs")
            assert ours[0].dtype == sync[0].dtype == np.float32
            for k in (1, 2, 3):
                if sync[k] is None:
                    assert ours[k] is None
                    continue
                assert ours[k].dtype == sync[k].dtype
                np.testing.assert_array_equal(ours[k], sync[k], err_msg=where)
            assert_infos_equal(ours[4], sync[4], where)
            if ours[2] is not None:
                n_done += int((ours[2] | ours[3]).sum())
    finally:
        for env in envs.values():
            env.close()
    assert n_done >= 4, n_done


def rollout(env: gym.Env, n_steps: int = 30) -> np.ndarray:
    """Observations of ``n_steps`` steps of a fixed action sequence."""
    observations = []
    for action in random_actions(n_steps, 2, seed=1)[:, 1]:  # the forward-driving row
        obs, _, terminated, truncated, _ = env.step(action)
        observations.append(obs)
        if terminated or truncated:
            break
    return np.array(observations)


def test_seeding_is_independent_of_history() -> None:
    fresh = gym.make(ENV_ID)
    used = gym.make(ENV_ID)
    used.reset(seed=99)
    rollout(used)
    used.reset()
    obs_fresh, info_fresh = fresh.reset(seed=5)
    obs_used, info_used = used.reset(seed=5)
    np.testing.assert_array_equal(obs_fresh, obs_used)
    np.testing.assert_array_equal(info_fresh["pose"], info_used["pose"])
    np.testing.assert_array_equal(fresh.unwrapped.batch.geometry, used.unwrapped.batch.geometry)
    np.testing.assert_array_equal(rollout(fresh), rollout(used))
    fresh.reset(seed=6)
    assert not np.array_equal(fresh.unwrapped.batch.geometry, used.unwrapped.batch.geometry), \
        "another seed must draw another path"


def test_pickling_mid_episode_continues_bitwise() -> None:
    env = gym.make(ENV_ID)
    env.reset(seed=3, options={"path": paths.figure_eight_waypoints()})
    rollout(env, 20)
    copy = pickle.loads(pickle.dumps(env))
    np.testing.assert_array_equal(rollout(env), rollout(copy))


# ------------------------------------------------------------------ bad input


@pytest.mark.parametrize("waypoints, rule", [
    ([[0.0, 0.0], [np.nan, 1.0]], "must be finite"),
    ([[0.0, 0.0]], "must have at least 2 points"),
    ([[0.0, 0.0], [1.0, 1.0], [1.0, 1.0]], "consecutive points must be distinct"),
    (np.zeros((4, 3)), r"must be an \(n, 2\) array"),
    (np.zeros(4), r"must be an \(n, 2\) array"),
], ids=["nan", "one point", "repeated", "3 columns", "flat"])
def test_bad_waypoints_name_the_option_and_the_rule(waypoints, rule) -> None:
    env = gym.make(ENV_ID)
    with pytest.raises(ValueError, match=r"options\['path'\] ?:? ?" + rule):
        env.reset(seed=0, options={"path": waypoints})


@pytest.mark.parametrize("value", [0.0, -0.3, np.nan])
def test_bad_max_curvature_names_the_option_and_the_rule(value) -> None:
    with pytest.raises(ValueError, match="max_curvature must be a finite number > 0"):
        gym.make(ENV_ID, max_curvature=value)
    env = gym.make(ENV_ID)
    with pytest.raises(ValueError, match="max_curvature must be a finite number > 0"):
        env.unwrapped.set_task(max_curvature=value)


# ------------------------------------------------------------------ agents

FAST_SUBSET = ("circle R=5 K2=0.99", "figure-eight K2=0.99", "sine lane random K",
               "random path 0", "random path 1")


@pytest.fixture(scope="module")
def path_env() -> gym.Env:
    env = gym.make(ENV_ID)
    yield env
    env.close()


@pytest.fixture(scope="module")
def fast_subset() -> list[tuple[str, dict, int]]:
    chosen = [case for case in evaluate.path_evaluation_set(2) if case[0] in FAST_SUBSET]
    assert [case[0] for case in chosen] == list(FAST_SUBSET)
    return chosen


@pytest.mark.parametrize("name", ["pid", "lqr", "pure_pursuit", "ppo"])
def test_agent_completes_the_path_set_without_termination(path_env, fast_subset, name):
    agent = make_agent(name, env=path_env)
    for label, options, seed in fast_subset:
        run = evaluate.run_episode(path_env, agent, label, options, seed)
        assert not run.terminated, f"{name} terminated on {label}"
        assert len(run.t) == 401, label
        assert run.progress[-1] >= 0.9 * 2.0 * 20.0, f"{name} on {label}: {run.progress[-1]}"
        if label.startswith("circle") and name != "ppo":
            steady = run.cross_track_error[len(run.t) // 2:]
            assert np.sqrt(np.mean(steady**2)) <= 0.02, f"{name}: circle steady RMS"


def test_ppo_picks_the_policy_of_the_env_task(path_env) -> None:
    from agents.ppo import shipped_policy_files

    line_model, _ = shipped_policy_files()
    path_model, path_stats = shipped_policy_files(path_env.unwrapped.task)
    assert line_model.name == "ppo_diffdrive.zip" and path_model.name == "ppo_path.zip"
    assert path_stats.is_file() and path_model.with_suffix(".json").is_file()
    agent = make_agent("ppo", env=path_env)
    obs, _ = path_env.reset(seed=0)
    assert agent.act(obs).shape == (2,)
    with pytest.raises(ValueError, match="another task"):
        make_agent("ppo", env=path_env, model_path=line_model)
    with pytest.raises(ValueError, match="another task"):
        make_agent("ppo", env=gym.make("DiffDriveLine-v0"), model_path=path_model)
    with pytest.raises(ValueError, match="no PPO policy is shipped"):
        shipped_policy_files("NoSuchTask")


@pytest.mark.parametrize("name", ["pid", "lqr"])
def test_curvature_feedforward_holds_the_turn(path_env, name, monkeypatch) -> None:
    """Starting on the circle with equal motors, the feed-forward holds the turn within
    a few mm from the first step; without it (curvature read as 0) the loop must first
    integrate the turn's bias and leaves the path by centimetres."""
    import importlib

    options = {"path": CIRCLE, "motor_constants": (1.0, 1.0),
               "initial_pose": (0.0, 0.0, 0.0)}
    run = evaluate.run_episode(path_env, make_agent(name, env=path_env), "circle", options)
    with_ff = np.max(np.abs(run.cross_track_error))
    monkeypatch.setattr(importlib.import_module(f"agents.{name}"), "curvature_ahead",
                        lambda m, distance: 0.0)
    run = evaluate.run_episode(path_env, make_agent(name, env=path_env), "circle", options)
    without_ff = np.max(np.abs(run.cross_track_error))
    assert with_ff <= FEEDFORWARD_MAX_ERROR < 0.01 <= without_ff, (with_ff, without_ff)


# ------------------------------------------------------------------ pure pursuit


def test_local_path_of_a_constant_curvature_is_the_circle() -> None:
    from agents.pure_pursuit import local_path

    k = 0.2
    s, x, y = local_path(np.array([0.0, 4.0]), np.array([k, k]), 3.0, 0.05)
    np.testing.assert_allclose(x, np.sin(k * s) / k, atol=1e-4)
    np.testing.assert_allclose(y, (1.0 - np.cos(k * s)) / k, atol=1e-4)


@pytest.mark.parametrize("k", [-0.3, 0.0, 0.1, 0.3])
def test_pursuit_on_the_path_asks_for_its_curvature(k) -> None:
    """On an arc, on the path and along its tangent, the pursuit arc is the path's."""
    from agents.pure_pursuit import local_path, pursuit_curvature

    _, x, y = local_path(np.array([0.0]), np.array([k]), 1.0, 0.01)
    assert pursuit_curvature(x, y, 0.0, 0.0, 0.4) == pytest.approx(k, abs=1e-4)


def test_pursuit_steers_back_towards_the_path() -> None:
    from agents.pure_pursuit import local_path, pursuit_curvature

    _, x, y = local_path(np.array([0.0]), np.array([0.0]), 2.0, 0.05)
    assert pursuit_curvature(x, y, 0.3, 0.0, 0.4) < 0.0  # left of the path: turn right
    assert pursuit_curvature(x, y, -0.3, 0.0, 0.4) > 0.0
    assert pursuit_curvature(x, y, -1.0, 0.0, 0.4) > 0.0  # beyond the look-ahead distance
    assert pursuit_curvature(x, y, 0.0, 0.3, 0.4) < 0.0  # turned left: turn right


def test_pure_pursuit_holds_the_line_task() -> None:
    """On the line (no curvature observed: a straight path) it holds the post's case to
    a steady RMS <= 1 cm, like PID and LQR, and random starts without termination."""
    env = gym.make("DiffDriveLine-v0")
    agent = make_agent("pure_pursuit", env=env)
    run = evaluate.run_episode(env, agent, "post", evaluate.POST_CASE)
    assert not run.terminated and len(run.t) == 401
    assert np.sqrt(np.mean(run.cross_track_error[200:] ** 2)) <= 0.01
    for seed in range(3):
        assert not evaluate.run_episode(env, agent, "random", {}, seed).terminated


def test_agents_read_the_preview_where_the_env_measures_it(path_env) -> None:
    from agents.base import EnvSettings, curvature_ahead, decode
    from diffdrive_gym.tasks.path.task import PREVIEW_DISTANCES, PathTask

    CURVATURE_PREVIEW = PathTask.CURVATURE_PREVIEW  # noqa: N806 (the task's decoding table)

    assert tuple(d for _, d in CURVATURE_PREVIEW) == (0.0, *PREVIEW_DISTANCES)
    names = path_env.unwrapped.observation_names
    assert all(name in names for name, _ in CURVATURE_PREVIEW)
    obs, _ = path_env.reset(seed=0, options={"path": CIRCLE})
    m = decode(obs, EnvSettings.from_env(path_env))
    assert curvature_ahead(m, 0.5) == pytest.approx(0.2, abs=1e-3)  # 1 / (5 m)


def test_a_start_at_the_figure_eight_crossing_matches_its_own_branch() -> None:
    """Regression: the first match after a reset starts at the path's first segment, so a
    start offset towards the other branch at the crossing is not matched to it (seed 2037
    once gave a heading error of -1.79 rad at reset and an immediate termination)."""
    env = gym.make("DiffDrivePath-v1")
    waypoints = paths.figure_eight_waypoints()
    for seed in range(2030, 2045):
        _, info = env.reset(seed=seed, options={"path": waypoints})
        assert abs(info["heading_error"]) <= env.unwrapped.task.start_heading + 1e-9
        assert abs(info["cross_track_error"]) <= env.unwrapped.task.start_offset + 1e-9
