"""Properties of the env's dynamics and bookkeeping.

- The env's path equals ``simulate()``'s at the control instants (same RK4, same substep).
- Hypothesis: from random valid robots, start poses and motor constants, random in-bounds
  action sequences give finite observations inside the observation space, rewards in
  [0, 1], and consistent termination reasons.
- A state that overflows is held at its last finite value: the observation stays finite.
- The reward pays for driving at v_ref on the line, not for parking or backing up.
- Determinism under a seed, pickling mid-episode, and SB3's SubprocVecEnv over gym.make.
"""

from __future__ import annotations

import contextlib
import functools
import math
import pickle
import signal

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

from diffdrive_gym import RobotParams, simulate
from diffdrive_gym.simulation.layout import STATE_NAMES
from diffdrive_gym.tasks import TERMINATION_REASONS, DiffDriveLineEnv

ENV_ID = "DiffDriveLine-v0"
STRAIGHT = {"motor_constants": (1.0, 1.0), "initial_pose": (0.0, 0.0, 0.0)}


# --------------------------------------------------------------- against simulate()


@pytest.mark.parametrize("action, hub_force, d", [
    ((1.0, 1.0), "wheel", 0.0),
    ((0.625, 0.625), "wheel", 0.1),  # exact in float32, so a * 24 is the same number
    ((0.75, -0.25), "wheel", 0.0),
    ((1.0, 1.0), "post", 0.0),
])
def test_env_path_equals_simulate_at_the_control_instants(action, hub_force, d) -> None:
    """options K = (1.0, 0.99), pose (0, 0, 0), constant action a: the env's state after
    k steps is simulate((24 a1, 24 a2), T, params=RobotParams(K2=0.99), dt=0.05/n_sub)
    at t = 0.05 k."""
    env = gym.make(ENV_ID, hub_force=hub_force, params={"d": d})
    raw = env.unwrapped
    raw.reset(seed=0, options={"motor_constants": (1.0, 0.99), "initial_pose": (0, 0, 0)})
    n_sub = raw.batch.n_substeps
    n_steps = 200  # 10 s
    traj = simulate((action[0] * 24.0, action[1] * 24.0), n_steps * 0.05,
                    params=RobotParams(K2=0.99, d=d), hub_force=hub_force, dt=0.05 / n_sub)
    assert len(traj.t) == n_steps * n_sub + 1
    for k in range(1, n_steps + 1):
        _, _, _, _, info = raw.step(np.array(action, np.float32))
        expected = traj.states[k * n_sub]
        np.testing.assert_allclose(raw.batch.states[0], expected, rtol=0, atol=1e-9,
                                   err_msg=f"step {k}")
        np.testing.assert_allclose(info["pose"], expected[:3], rtol=0, atol=1e-9)
    if hub_force == "post" and action == (1.0, 1.0):
        # the post's headline: a 1 % weaker motor 2 drifts to y(10 s) = -2.4425 m
        assert raw.batch.states[0, STATE_NAMES.index("y")] == pytest.approx(-2.4425, abs=5e-4)


# ---------------------------------------------------------------- property test


@contextlib.contextmanager
def time_limit(seconds: int):
    """Raise TimeoutError in the block after ``seconds`` (SIGALRM; main thread, Unix)."""

    def expire(signum, frame):
        raise TimeoutError(f"took longer than {seconds} s")

    previous = signal.signal(signal.SIGALRM, expire)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)


def robots(d_sign: int) -> st.SearchStrategy[dict]:
    """RobotParams fields in sensible ranges; d in +-[0.01, 0.3] m with the given sign."""
    d = st.floats(0.01, 0.3).map(lambda value: d_sign * value)
    return st.fixed_dictionaries({
        "Izz": st.floats(0.5, 20.0), "t_w": st.floats(0.05, 0.3), "m_w": st.floats(0.5, 5.0),
        "r": st.floats(0.05, 0.3), "m_b": st.floats(5.0, 100.0), "w": st.floats(0.2, 1.0),
        "d": d, "R": st.floats(0.02, 1.0), "L": st.floats(2e-5, 1e-3),
    })


POSES = st.tuples(st.floats(-50.0, 50.0), st.floats(-3.0, 3.0), st.floats(-4.0, 4.0))
MOTOR_CONSTANTS = st.tuples(st.floats(0.3, 3.0), st.floats(0.3, 3.0))
ACTIONS = st.lists(st.tuples(st.floats(-1.0, 1.0, width=32), st.floats(-1.0, 1.0, width=32)),
                   min_size=1, max_size=40)
PROPERTY_SETTINGS = settings(
    derandomize=True, max_examples=150, deadline=None, database=None,
    phases=(Phase.explicit, Phase.generate),  # no shrinking: a hang would repeat per attempt
    suppress_health_check=[HealthCheck.too_slow],
)


def check_random_run(robot: dict, hub_force: str, pose: tuple, motor_constants: tuple,
                     actions: list) -> None:
    """Make, reset and step one env; every observation finite and inside the space."""
    with time_limit(5):
        given = (min(motor_constants), max(motor_constants))
        env = DiffDriveLineEnv(params=robot, hub_force=hub_force, motor_constant_range=given,
                              motor_constant_bounds=given)
        obs, info = env.reset(seed=0, options={"motor_constants": motor_constants,
                                               "initial_pose": pose})
    assert np.all(np.isfinite(obs)) and obs in env.observation_space
    for action in actions:  # the unwrapped env keeps stepping after an episode end
        obs, reward, terminated, truncated, info = env.step(np.array(action, np.float32))
        assert obs.dtype == np.float32
        assert np.all(np.isfinite(obs)), (obs, info)
        assert obs in env.observation_space, obs
        assert math.isfinite(reward) and 0.0 <= reward <= 1.0
        assert truncated is False
        reason = env.termination_reasons[info["termination_reason"]]
        assert terminated == (reason != "none")
        if reason == "cross_track_error":
            assert abs(info["cross_track_error"]) > env.task.max_cross_track
        if reason == "heading_error":
            assert abs(info["heading_error"]) > env.task.max_heading_error
        np.testing.assert_array_equal(obs[9:11], action)  # float32 actions, in range


@PROPERTY_SETTINGS
@given(robot=robots(+1), hub_force=st.sampled_from(["wheel", "post"]), pose=POSES,
       motor_constants=MOTOR_CONSTANTS, actions=ACTIONS)
def test_observations_stay_finite_and_inside_the_space(robot, hub_force, pose,
                                                      motor_constants, actions) -> None:
    """Centre of mass ahead of the axle (d > 0)."""
    check_random_run(robot, hub_force, pose, motor_constants, actions)


@PROPERTY_SETTINGS
@given(robot=robots(-1), hub_force=st.sampled_from(["wheel", "post"]), pose=POSES,
       motor_constants=MOTOR_CONSTANTS, actions=ACTIONS)
def test_observations_stay_finite_with_the_centre_of_mass_behind_the_axle(
        robot, hub_force, pose, motor_constants, actions) -> None:
    """d < 0: driving forward is then physically unstable (a Jacobian eigenvalue with a
    positive real part), which the env must survive as well."""
    check_random_run(robot, hub_force, pose, motor_constants, actions)


@pytest.mark.parametrize("params, hub_force", [
    ({"d": -0.3, "r": 0.3, "m_b": 100.0}, "wheel"),
    ({"d": -0.1}, "post"),
])
def test_an_unstable_robot_can_be_made_and_stepped(params: dict, hub_force: str) -> None:
    """Regression: with an unstable mode (eigenvalue real part > 0 at a probe state),
    ``core.stable_substeps`` must still return (RK4 cannot, and need not, make a
    physically unstable mode decay)."""
    with time_limit(5):
        env = DiffDriveLineEnv(params=params, hub_force=hub_force)
        obs, _ = env.reset(seed=0, options=STRAIGHT)
        for _ in range(20):
            obs = env.step(np.array([0.9, 0.9], np.float32))[0]
    assert np.all(np.isfinite(obs)) and obs in env.observation_space


def test_a_diverging_state_is_held_and_observed_finite() -> None:
    env = DiffDriveLineEnv()
    env.reset(seed=0, options=STRAIGHT)
    env.step(np.array([0.5, 0.5], np.float32))
    env.batch.states[0, STATE_NAMES.index("phi1_dot")] = 1e300  # forced: overflows in RK4
    held = env.batch.states[0].copy()
    obs, reward, terminated, _, info = env.step(np.array([0.5, 0.5], np.float32))
    assert terminated and TERMINATION_REASONS[info["termination_reason"]] == "non_finite_state"
    assert reward == 0.0
    assert np.all(np.isfinite(obs)) and obs in env.observation_space
    np.testing.assert_array_equal(env.batch.states[0], held)


# ---------------------------------------------------------------------- reward


def mean_late_reward(action: tuple[float, float], n_steps: int = 120) -> float:
    env = DiffDriveLineEnv()
    env.reset(seed=0, options=STRAIGHT)
    rewards = [env.step(np.array(action, np.float32))[1] for _ in range(n_steps)]
    return float(np.mean(rewards[n_steps // 2:]))


def test_driving_at_v_ref_pays_and_parking_or_backing_up_does_not() -> None:
    cruise = 2.0 / 3.6  # steady speed = a * 24 V / K * r = a * 3.6 m/s
    assert mean_late_reward((cruise, cruise)) > 0.9
    assert mean_late_reward((0.0, 0.0)) < 1e-3  # parked on the line
    assert mean_late_reward((-cruise, -cruise)) < 1e-3  # backing up along the line
    assert mean_late_reward((1.0, 1.0)) < 0.5  # 3.6 m/s is too fast


def test_the_reward_is_its_documented_terms_with_the_approach_and_action_rate_terms() -> None:
    """reward = speed gate * (w_t track + w_h heading + w_a approach) * (1 - w_e effort)
    * (1 - w_r action rate), each term as its docstring states; the approach term exists
    only with a weight above 0."""
    weights = dict(track_weight=0.5, track_length=0.01, heading_weight=0.3,
                   approach_weight=0.2, approach_length=0.4, effort_weight=0.1,
                   action_rate_weight=0.35, action_rate_scale=0.2)
    env = DiffDriveLineEnv(**weights)
    assert env.reward_names == ("speed", "track", "heading", "approach", "effort",
                                "action_rate")
    assert "approach" not in DiffDriveLineEnv().reward_names
    env.reset(seed=3)
    previous = np.zeros(2)
    for action in actions_for(40, seed=3):
        _, reward, terminated, truncated, info = env.step(action)
        e, psi = info["cross_track_error"], info["heading_error"]
        assert info["reward_approach"] == pytest.approx(math.exp(-abs(e) / 0.4), rel=1e-12)
        assert info["reward_track"] == pytest.approx(math.exp(-abs(e) / 0.01), rel=1e-12)
        rate = np.abs(action - previous).mean()
        assert info["reward_action_rate"] == pytest.approx(1 - math.exp(-rate / 0.2),
                                                           rel=1e-6, abs=1e-7)
        expected = info["reward_speed"] * (
            0.5 * info["reward_track"] + 0.3 * 0.5 * (1 + math.cos(psi))
            + 0.2 * info["reward_approach"]) * (1 - 0.1 * info["reward_effort"]) * (
            1 - 0.35 * info["reward_action_rate"])
        assert reward == pytest.approx(expected, rel=1e-12)
        assert 0.0 <= reward <= 1.0
        previous = action.astype(np.float64)
        if terminated or truncated:
            break


@pytest.mark.parametrize(("settings", "message"), [
    (dict(approach_weight=0.1), "track_weight + heading_weight + approach_weight must be <= 1"),
    (dict(approach_weight=-0.1), "approach_weight must be >= 0"),
    (dict(approach_length=0.0), "approach_length"),
])
def test_bad_approach_settings_are_refused(settings: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message.replace("+", r"\+")):
        DiffDriveLineEnv(**settings)


# ----------------------------------------------------------------- determinism


def run(env: gym.Env, actions: np.ndarray, seed: int | None) -> list:
    """Step ``env`` through ``actions``, resetting (unseeded) after each episode end."""
    out = [env.reset(seed=seed)]
    for action in actions:
        step = env.step(action)
        out.append(step)
        if step[2] or step[3]:
            out.append(env.reset())
    return out


def assert_same_run(run_a: list, run_b: list) -> None:
    assert len(run_a) == len(run_b)
    for a, b in zip(run_a, run_b, strict=True):
        np.testing.assert_array_equal(a[0], b[0])
        assert a[1:-1] == b[1:-1]  # reward, terminated, truncated (or nothing on reset)
        for key in ("pose", "motor_constants", "cross_track_error", "speed"):
            np.testing.assert_array_equal(a[-1][key], b[-1][key])


def actions_for(n: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.clip(0.5 + 0.7 * rng.uniform(-1, 1, (n, 2)), -1, 1).astype(np.float32)


SHORT = dict(max_cross_track=0.4, start_offset=0.3, max_episode_steps=60)


def test_same_seed_gives_bitwise_identical_trajectories() -> None:
    actions = actions_for(300)
    run_a = run(gym.make(ENV_ID, **SHORT), actions, seed=42)
    run_b = run(gym.make(ENV_ID, **SHORT), actions, seed=42)
    assert sum(len(step) == 2 for step in run_a) >= 4  # several episodes
    assert_same_run(run_a, run_b)
    run_c = run(gym.make(ENV_ID, **SHORT), actions, seed=43)
    assert not np.array_equal(run_a[0][0], run_c[0][0])


def test_reseeding_the_same_env_replays_it() -> None:
    env = gym.make(ENV_ID, **SHORT)
    actions = actions_for(150, seed=1)
    first = run(env, actions, seed=7)
    assert_same_run(run(env, actions, seed=7), first)


def test_pickled_env_continues_identically() -> None:
    actions = actions_for(200, seed=2)
    env = gym.make(ENV_ID, **SHORT)
    run(env, actions[:33], seed=5)  # mid-episode, after an episode end or two
    copy = pickle.loads(pickle.dumps(env))
    assert copy.unwrapped.batch.n_substeps == env.unwrapped.batch.n_substeps
    assert_same_run(run(copy, actions[33:], seed=None), run(env, actions[33:], seed=None))


def test_sb3_subproc_vec_env_matches_dummy_vec_env() -> None:
    """Two gym.make envs in worker processes ("forkserver") give the same observations as
    in this process: the env functions pickle, and the kernels load from the disk cache."""
    make = functools.partial(gym.make, f"diffdrive_gym:{ENV_ID}", max_cross_track=0.4,
                             start_offset=0.3, max_episode_steps=15)
    actions = np.stack([actions_for(30, seed=3), actions_for(30, seed=4)], axis=1)
    results = []
    for venv in (SubprocVecEnv([make, make], start_method="forkserver"),
                 DummyVecEnv([make, make])):
        try:
            venv.seed(9)
            steps = [venv.reset()]
            for step_actions in actions:
                obs, reward, done, infos = venv.step(step_actions)
                terminal = [info.get("terminal_observation") for info in infos]
                steps.append((obs, reward, done, terminal))
            results.append(steps)
        finally:
            venv.close()
    subproc, dummy = results
    np.testing.assert_array_equal(subproc[0], dummy[0])
    n_done = 0
    for a, b in zip(subproc[1:], dummy[1:], strict=True):
        np.testing.assert_array_equal(a[0], b[0])
        np.testing.assert_array_equal(a[1].astype(np.float32), b[1])  # Subproc: float64
        np.testing.assert_array_equal(a[2], b[2])
        for x, y in zip(a[3], b[3], strict=True):
            assert (x is None) == (y is None)
            if x is not None:
                np.testing.assert_array_equal(x, y)
        n_done += int(np.sum(a[2]))
    assert n_done >= 2
