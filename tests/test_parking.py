"""``DiffDriveParking-v0``: drive to a goal pose and stop, a goal env.

- The start and goal distributions, the reset option ``goal``, the success rule at its
  thresholds (5 cm, 5 degrees, 2 cm/s, 0.05 rad/s) and its info (``is_success``).
- Gymnasium-Robotics' goal-env API: ``compute_reward`` / ``compute_terminated`` equal
  what ``step`` returns, bit for bit, vectorised, and meaningfully under HER relabelling;
  SB3's ``HerReplayBuffer`` trains SAC on it (the native adapter and ``make_vec_env``).
- The Dict observation with the real clients: the native vector env equals Gymnasium's
  Sync and Async vector envs in every autoreset mode (Dict obs batched as
  ``batch_space``), Gymnasium's ``FlattenObservation``, TorchRL's specs; the flat id trains
  PPO; the renderer draws the goal; agents that cannot park say so.
"""

from __future__ import annotations

import math
import os
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import diffdrive_gym  # noqa: F401 (registers the ids)
from diffdrive_gym.tasks.parking.env import DiffDriveParkingEnv, DiffDriveParkingVectorEnv
from diffdrive_gym.tasks.parking.quantities import goal_vectors

ENV_ID = "DiffDriveParking-v0"
KEYS = ("observation", "achieved_goal", "desired_goal")
REST = np.zeros(2, np.float32)
BONUS = 10.0
MODES = (AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP, AutoresetMode.DISABLED)


def parked_at(offset: tuple[float, float, float], **kwargs) -> tuple[bool, float, dict]:
    """One step at rest with the goal at the origin facing +x and the robot at ``offset``:
    (terminated, reward, info)."""
    env = gym.make(ENV_ID, **kwargs)
    env.reset(seed=0, options={"goal": (0.0, 0.0, 0.0), "initial_pose": offset,
                               "motor_constants": (1.0, 1.0)})
    _, reward, terminated, _, info = env.step(REST)
    return terminated, reward, info


def random_episode(env, seed: int, steps: int = 120):
    """(obs, reward, terminated, truncated, info) of every step of random driving."""
    env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    for _ in range(steps):
        out = env.step(np.clip(rng.normal(0.3, 0.6, 2), -1, 1).astype(np.float32))
        yield out
        if out[2] or out[3]:
            env.reset()


# ------------------------------------------------------------------ the task


def test_reset_options_place_the_robot_and_the_goal() -> None:
    env = gym.make(ENV_ID)
    obs, info = env.reset(seed=0, options={"goal": (2.0, 1.0, 1.57),
                                           "initial_pose": (0.0, 0.0, 0.0),
                                           "motor_constants": (1.0, 0.99)})
    assert set(obs) == set(KEYS) and all(obs[k].dtype == np.float32 for k in KEYS)
    assert obs in env.observation_space
    np.testing.assert_array_equal(obs["desired_goal"], goal_vectors([2.0, 1.0, 1.57]))
    np.testing.assert_array_equal(obs["achieved_goal"], goal_vectors([0.0, 0.0, 0.0]))
    np.testing.assert_array_equal(info["motor_constants"], (1.0, 0.99))
    assert info["distance_to_goal"] == pytest.approx(math.hypot(2.0, 1.0))
    assert info["heading_error"] == pytest.approx(-1.57)
    assert info["is_success"] is False
    assert info["speed"] == 0.0 and info["yaw_rate"] == 0.0


def test_goals_are_drawn_1_to_4_m_away_with_any_heading() -> None:
    env = gym.make(ENV_ID)
    distances, headings, starts = [], [], []
    for seed in range(60):
        obs, info = env.reset(seed=seed)
        distances.append(info["distance_to_goal"])
        goal = obs["desired_goal"]
        headings.append(math.atan2(goal[3], goal[2]))
        starts.append(info["pose"])
        np.testing.assert_array_equal(obs["observation"], np.zeros(8))  # at rest
    assert min(distances) >= 1.0 and max(distances) <= 4.0
    assert np.std(distances) > 0.5
    assert min(headings) < -2.5 and max(headings) > 2.5  # any heading
    starts = np.array(starts)
    np.testing.assert_array_equal(starts[:, :2], 0.0)  # at the origin, any heading
    assert np.ptp(starts[:, 2]) > 5.0


@pytest.mark.parametrize("offset, parked", [
    ((0.0, 0.0, 0.0), True),
    ((0.049, 0.0, 0.0), True),
    ((0.0, 0.051, 0.0), False),
    ((0.0, 0.0, math.radians(4.9)), True),
    ((0.0, 0.0, math.radians(5.1)), False),
    ((0.03, -0.03, -math.radians(4.5)), True),
    ((0.04, 0.04, 0.0), False),  # 5.7 cm
], ids=["on_it", "4.9cm", "5.1cm", "4.9deg", "5.1deg", "both_inside", "5.7cm"])
def test_success_within_5_cm_and_5_degrees_at_rest(offset, parked: bool) -> None:
    terminated, reward, info = parked_at(offset)
    assert terminated is parked and bool(info["is_success"]) is parked
    reason = gym.make(ENV_ID).unwrapped.termination_reasons[info["termination_reason"]]
    assert reason == ("parked" if parked else "none")
    assert (reward > 0) is parked  # the bonus beats every cost at the goal
    if parked:
        assert info["reward_parked"] == 1.0 and reward <= BONUS


def test_no_success_while_moving_faster_than_2_cm_s_or_turning_faster_than_0_05_rad_s() -> None:
    """Drive through the goal: the robot passes it but only succeeds once it is stopped."""
    env = gym.make(ENV_ID)
    env.reset(seed=0, options={"goal": (0.3, 0.0, 0.0), "initial_pose": (0.0, 0.0, 0.0),
                               "motor_constants": (1.0, 1.0)})
    passed = False
    for _ in range(40):
        _, _, terminated, _, info = env.step(np.full(2, 0.3, np.float32))
        if info["distance_to_goal"] <= 0.05 and abs(info["heading_error"]) <= 0.087:
            passed = True
            assert abs(info["speed"]) >= 0.02 and not terminated
    assert passed, "the robot never passed through the goal"
    # at the goal pose but spinning: no success either
    env.reset(seed=0, options={"goal": (0.0, 0.0, 0.0), "initial_pose": (0.0, 0.0, 0.0),
                               "motor_constants": (1.0, 1.0)})
    _, _, terminated, _, info = env.step(np.array([0.02, -0.02], np.float32))
    assert abs(info["yaw_rate"]) >= 0.05 and not terminated
    assert info["distance_to_goal"] <= 0.05 and abs(info["heading_error"]) <= 0.087


def test_the_tolerances_are_settings() -> None:
    assert parked_at((0.08, 0.0, 0.0), position_tolerance=0.1)[0]
    assert not parked_at((0.08, 0.0, 0.0))[0]
    with pytest.raises(ValueError, match="heading_tolerance"):
        gym.make(ENV_ID, heading_tolerance=4.0)
    with pytest.raises(ValueError, match="goal_distance_range"):
        gym.make(ENV_ID, goal_distance_range=(4.0, 1.0))


@pytest.mark.parametrize("goal", [(1.0, 2.0), (0.0, np.nan, 0.0), "here", None],
                         ids=["short", "nan", "string", "none"])
def test_a_bad_goal_option_names_itself(goal) -> None:
    env = gym.make(ENV_ID)
    with pytest.raises(ValueError, match=r"options\['goal'\]"):
        env.reset(seed=0, options={"goal": goal})


def test_the_reward_is_negative_until_parked_and_documented_so() -> None:
    env = gym.make(ENV_ID)
    rewards = [out[1] for out in random_episode(env, seed=3, steps=60)]
    assert max(rewards) < 0.0 and min(rewards) >= -1.4
    assert "in [-1.4, 10] (negative where" in DiffDriveParkingEnv.__doc__


# ------------------------------------------------------------------ goal-env API


@pytest.mark.parametrize("env_id", [ENV_ID, "DiffDriveParkingRandomized-v0"])
def test_compute_reward_equals_the_step_reward_bitwise(env_id: str) -> None:
    env = gym.make(env_id)
    inner = env.unwrapped
    achieved, desired, rewards, ends = [], [], [], []
    for obs, reward, terminated, _, info in random_episode(env, seed=1, steps=150):
        assert inner.compute_reward(obs["achieved_goal"], obs["desired_goal"], info) == reward
        assert inner.compute_terminated(obs["achieved_goal"], obs["desired_goal"], {}) \
            == terminated
        assert inner.compute_truncated(obs["achieved_goal"], obs["desired_goal"], {}) is False
        achieved.append(obs["achieved_goal"])
        desired.append(obs["desired_goal"])
        rewards.append(reward)
        ends.append(terminated)
    batch = inner.compute_reward(np.array(achieved), np.array(desired), [{}] * len(rewards))
    assert batch.shape == (len(rewards),)
    np.testing.assert_array_equal(batch, rewards)
    grid = inner.compute_reward(np.array(achieved)[None], np.array(desired)[:, None], None)
    assert grid.shape == (len(rewards), len(rewards))  # broadcasts like numpy
    np.testing.assert_array_equal(np.diag(grid), rewards)


def test_relabelled_goals_are_meaningful() -> None:
    """HER replaces the desired goal with one achieved later: reaching exactly what was
    achieved (pose and motion) is a success; a goal 1 m off costs as much as the real one."""
    env = gym.make(ENV_ID)
    env.reset(seed=0, options={"initial_pose": (0.0, 0.0, 0.0), "goal": (1.0, 0.0, 0.0)})
    for _ in range(10):
        obs, reward, *_ = env.step(np.full(2, 0.6, np.float32))
    inner = env.unwrapped
    achieved = obs["achieved_goal"]
    assert achieved[4] > 0  # moving: the achieved goal carries the motion
    assert inner.compute_terminated(achieved, achieved, {})
    assert inner.compute_reward(achieved, achieved, {}) == BONUS
    state = inner.batch.states[0]
    elsewhere = goal_vectors([state[0] + 1.0, state[1], state[2]], [0.0, 0.0])
    moved = inner.compute_reward(achieved, elsewhere, {})
    assert moved < 0.0 and not inner.compute_terminated(achieved, elsewhere, {})


@pytest.mark.parametrize("bad", [np.zeros(5), np.full(6, np.nan), "goal", None],
                         ids=["wrong_size", "nan", "string", "none"])
def test_compute_reward_rejects_bad_goals(bad) -> None:
    inner = gym.make(ENV_ID).unwrapped
    with pytest.raises(ValueError, match="achieved_goal"):
        inner.compute_reward(bad, np.zeros(6), {})


def test_sac_with_her_trains_on_the_native_adapter_and_on_make_vec_env() -> None:
    import torch
    from stable_baselines3 import SAC, HerReplayBuffer
    from stable_baselines3.common.env_util import make_vec_env

    from diffdrive_gym.integrations.sb3 import DiffDriveVecEnv

    torch.set_num_threads(1)
    for venv in (DiffDriveVecEnv(4, env_id=ENV_ID, max_episode_steps=25),
                 make_vec_env(ENV_ID, n_envs=2, seed=0, env_kwargs={"max_episode_steps": 25})):
        model = SAC("MultiInputPolicy", venv, replay_buffer_class=HerReplayBuffer,
                    replay_buffer_kwargs={"n_sampled_goal": 4,
                                          "goal_selection_strategy": "future"},
                    learning_starts=100, batch_size=64, seed=0,
                    policy_kwargs={"net_arch": [32, 32]})
        model.learn(300)
        assert model.num_timesteps >= 300
        assert len(model.ep_success_buffer) > 0  # is_success reached SB3 at episode ends
        sample = model.replay_buffer.sample(16)
        assert torch.isfinite(sample.rewards).all()
        venv.close()


def test_ppo_trains_on_the_flat_id() -> None:
    import torch
    from stable_baselines3 import PPO

    from diffdrive_gym.integrations.sb3 import DiffDriveVecEnv

    torch.set_num_threads(1)
    venv = DiffDriveVecEnv(4, env_id="DiffDriveParkingFlat-v0")
    assert venv.observation_space.shape == (12,)
    model = PPO("MlpPolicy", venv, n_steps=32, batch_size=64, n_epochs=1, seed=0)
    model.learn(256)
    assert model.num_timesteps >= 256


def test_the_flat_observation_holds_the_goal_in_the_robot_frame() -> None:
    options = {"goal": (2.0, 1.0, 2.0), "initial_pose": (0.5, -0.5, 0.7),
               "motor_constants": (1.0, 1.0)}
    flat, goal = gym.make("DiffDriveParkingFlat-v0"), gym.make(ENV_ID)
    assert not hasattr(flat.unwrapped, "compute_reward")  # not a goal env
    obs, _ = flat.reset(seed=0, options=options)
    dict_obs, _ = goal.reset(seed=0, options=options)
    np.testing.assert_array_equal(obs[:8], dict_obs["observation"])
    dx, dy, h = 1.5, 1.5, 0.7
    expected = [(math.cos(h) * dx + math.sin(h) * dy) / 5.0,
                (-math.sin(h) * dx + math.cos(h) * dy) / 5.0, math.cos(2.0 - h),
                math.sin(2.0 - h)]
    np.testing.assert_allclose(obs[8:], expected, rtol=1e-6)
    from agents.base import EnvSettings

    for env, o in ((flat, obs), (goal, dict_obs)):
        m = EnvSettings.from_env(env).decoder(o)
        assert m.goal_forward == pytest.approx(expected[0] * 5.0, abs=1e-5)
        assert m.goal_left == pytest.approx(expected[1] * 5.0, abs=1e-5)
        assert m.goal_heading == pytest.approx(2.0 - h, abs=1e-5)


# ------------------------------------------------------------------ vector env, clients


def make_vector(mode: str, autoreset_mode: AutoresetMode, n: int = 3):
    kwargs = {"max_episode_steps": 20, "goal_distance_range": (0.05, 0.3)}
    if mode == "vector_entry_point":
        return gym.make_vec(ENV_ID, n, vectorization_mode=mode, autoreset_mode=autoreset_mode,
                            **kwargs)
    vector_kwargs = {"autoreset_mode": autoreset_mode}
    if mode == "async":
        vector_kwargs["context"] = "fork"
    return gym.make_vec(ENV_ID, n, vectorization_mode=mode, vector_kwargs=vector_kwargs,
                        **kwargs)


def assert_same(ours, reference, where: str) -> None:
    """Equal (recursively: tuples, dicts, object arrays of dicts, arrays) with equal
    dtypes."""
    if isinstance(reference, tuple):
        assert isinstance(ours, tuple) and len(ours) == len(reference), where
        for k, (a, b) in enumerate(zip(ours, reference, strict=True)):
            assert_same(a, b, f"{where}[{k}]")
    elif isinstance(reference, dict):
        assert isinstance(ours, dict) and set(ours) == set(reference), where
        for key in reference:
            assert_same(ours[key], reference[key], f"{where}[{key!r}]")
    elif isinstance(reference, np.ndarray) and reference.dtype == object:
        assert isinstance(ours, np.ndarray) and ours.dtype == object, where
        for j, value in enumerate(reference):
            if value is not None:
                assert_same(ours[j], value, f"{where}[{j}]")
    else:
        assert np.asarray(ours).dtype == np.asarray(reference).dtype, where
        np.testing.assert_array_equal(ours, reference, err_msg=where)


@pytest.mark.parametrize("autoreset_mode", MODES, ids=lambda m: m.name)
def test_native_equals_sync_equals_async_with_dict_observations(autoreset_mode) -> None:
    """obs (dicts of batched arrays), rewards, ends and infos (is_success included;
    SAME_STEP's final_obs dicts) equal Gymnasium's vector envs of single envs, over
    episodes that succeed (the first: at the goal, parked at once) and truncate."""
    envs = [make_vector(mode, autoreset_mode)
            for mode in ("vector_entry_point", "sync", "async")]
    assert isinstance(envs[0].unwrapped, DiffDriveParkingVectorEnv)
    assert envs[0].observation_space == envs[1].observation_space
    rng = np.random.default_rng(0)
    at_goal = {"goal": (0.0, 0.0, 0.0), "initial_pose": (0.0, 0.0, 0.0)}
    outs = [env.reset(seed=4, options=at_goal) for env in envs]
    successes = 0
    try:
        for t in range(60):
            for out in outs[1:]:
                assert_same(outs[0], out, f"{autoreset_mode.name} step {t}")
            actions = rng.uniform(-1, 1, (3, 2)) if t else np.zeros((3, 2))  # parked at once
            outs = [env.step(actions.astype(np.float32)) for env in envs]
            infos = outs[0][4]
            ended = infos.get("final_info", infos)  # SAME_STEP: the ended episodes' info
            successes += int(ended["is_success"][ended["_is_success"]].sum())
            if autoreset_mode == AutoresetMode.DISABLED:
                done = outs[0][2] | outs[0][3]
                if done.any():
                    for out in outs[1:]:
                        assert_same(outs[0], out, f"{autoreset_mode.name} step {t}")
                    outs = [env.reset(options={"reset_mask": done.copy()}) for env in envs]
    finally:
        for env in envs:
            env.close()
    assert successes >= 1


def test_single_env_equals_vector_env_row_bitwise() -> None:
    venv = gym.make_vec(ENV_ID, 3)
    obs, _ = venv.reset(seed=7)
    single = gym.make(ENV_ID)
    single_obs, _ = single.reset(seed=8)
    actions = np.random.default_rng(1).uniform(-1, 1, (50, 3, 2)).astype(np.float32)
    for step in actions:
        for key in KEYS:
            np.testing.assert_array_equal(obs[key][1], single_obs[key])
        obs, reward, *_ = venv.step(step)
        single_obs, single_reward, *_ = single.step(step[1])
        assert reward[1] == single_reward


def test_gymnasium_flatten_observation_and_vector_wrappers() -> None:
    from gymnasium.utils.env_checker import check_env
    from gymnasium.wrappers import FlattenObservation
    from gymnasium.wrappers.vector import RecordEpisodeStatistics

    env = FlattenObservation(gym.make(ENV_ID))
    obs, _ = env.reset(seed=0)
    assert obs.shape == (20,) and obs in env.observation_space
    with warnings.catch_warnings():  # Gymnasium notes that a wrapped env is checked
        warnings.filterwarnings("ignore", message=".*different from the unwrapped")
        check_env(FlattenObservation(DiffDriveParkingEnv()), skip_render_check=True)
    venv = RecordEpisodeStatistics(gym.make_vec(ENV_ID, 2, max_episode_steps=5))
    venv.reset(seed=0)
    for _ in range(5):
        *_, infos = venv.step(np.zeros((2, 2), np.float32))
    assert infos["_episode"].all() and np.all(infos["episode"]["l"] == 5)


def test_torchrl_takes_the_dict_observation() -> None:
    from torchrl.envs import GymEnv, GymWrapper
    from torchrl.envs.utils import check_env_specs

    env = GymEnv(ENV_ID, max_episode_steps=30)
    check_env_specs(env)
    rollout = env.rollout(40, break_when_any_done=False)
    for key in KEYS:
        assert rollout["next", key].shape[-1] in (6, 8)
    # DISABLED, TorchRL's preferred mode (its SAME_STEP reader of final observations does
    # not take Dict ones: TorchRL 0.15 fails so on Gymnasium's own SyncVectorEnv too)
    vector = GymWrapper(gym.make_vec(ENV_ID, 4, autoreset_mode=AutoresetMode.DISABLED,
                                     max_episode_steps=30))
    check_env_specs(vector)
    assert vector.rollout(40, break_when_any_done=False).batch_size == (4, 40)


def test_the_sb3_adapter_takes_dict_observations() -> None:
    from diffdrive_gym.integrations.sb3 import DiffDriveVecEnv

    venv = DiffDriveVecEnv(3, env_id=ENV_ID, max_episode_steps=4)
    obs = venv.reset()
    assert set(obs) == set(KEYS) and obs["observation"].shape == (3, 8)
    for _ in range(4):
        obs, reward, dones, infos = venv.step(np.zeros((3, 2), np.float32))
    assert dones.all()
    for info in infos:
        assert set(info["terminal_observation"]) == set(KEYS)
        assert info["TimeLimit.truncated"] and info["is_success"] in (True, False)
    rewards = venv.env_method("compute_reward", obs["achieved_goal"], obs["desired_goal"],
                              [{}] * 3, indices=[0])
    assert len(rewards) == 1 and rewards[0].shape == (3,)


# ------------------------------------------------------------------ drawing, agents


def test_the_goal_is_drawn_where_it_is() -> None:
    os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
    from diffdrive_gym.render import palette

    env = gym.make(ENV_ID, render_mode="rgb_array")
    env.reset(seed=0, options={"goal": (1.0, 0.0, 0.0), "initial_pose": (0.0, 0.0, 0.0)})
    frame = env.render()
    goal = np.all(np.abs(frame.astype(int) - np.array(palette.GOAL_COLOUR)) <= 6, axis=2)
    rows, cols = np.nonzero(goal)
    assert rows.size > 30
    assert abs(np.median(rows) - 200) <= 4  # on the robot's row
    assert 300 + 80 - 8 <= cols.min() <= 300 + 80 + 2  # 1 m = 80 px to the right
    env.reset(seed=0, options={"goal": (20.0, 0.0, 0.0), "initial_pose": (0.0, 0.0, 0.0)})
    far = np.all(np.abs(env.render().astype(int) - np.array(palette.GOAL_COLOUR)) <= 6,
                 axis=2)
    assert 0 < far.sum() < 600 and np.nonzero(far)[1].min() > 400  # a pointer at the edge


@pytest.mark.parametrize("name", ["open_loop", "pid", "lqr", "pure_pursuit", "ppo"])
def test_agents_that_cannot_park_say_so(name: str) -> None:
    from agents import make_agent

    with pytest.raises(ValueError, match="cannot run ParkingTask"):
        make_agent(name, env=gym.make(ENV_ID))


def test_make_and_make_vec_from_a_clean_process() -> None:
    from test_env_contract import run_clean

    out = run_clean("""
        import json
        import numpy as np
        import gymnasium as gym
        env = gym.make("diffdrive_gym:DiffDriveParking-v0")
        venv = gym.make_vec("diffdrive_gym:DiffDriveParking-v0", num_envs=4)
        env.reset(seed=0)
        venv.reset(seed=0)
        steps = 0
        while True:
            steps += 1
            *_, terminated, truncated, _ = env.step(np.full(2, 0.3, np.float32))
            if terminated or truncated:
                break
        for _ in range(399):
            venv.step(np.full((4, 2), 0.3, np.float32))
        *_, vterm, vtrunc, _ = venv.step(np.full((4, 2), 0.3, np.float32))
        print(json.dumps({"single": type(env.unwrapped).__name__, "steps": steps,
                          "truncated": bool(truncated), "vector": type(venv).__name__,
                          "vector_truncated": vtrunc.tolist()}))
    """)
    assert out == {"single": "DiffDriveParkingEnv", "steps": 400, "truncated": True,
                   "vector": "DiffDriveParkingVectorEnv", "vector_truncated": [True] * 4}


def test_extra_observations_join_the_observation_group() -> None:
    from diffdrive_gym.engine import robot_terms
    from diffdrive_gym.engine.terms import ObservationTerm

    extra = (ObservationTerm("yaw_rate_again", robot_terms.yaw_rate, {"scale": 1.0}),)
    env = gym.make(ENV_ID, extra_observations=extra)
    assert env.observation_space["observation"].shape == (9,)
    assert env.observation_space["achieved_goal"].shape == (6,)
    obs, _ = env.reset(seed=0)
    for _ in range(5):
        obs, reward, *_ = env.step(np.array([0.5, -0.2], np.float32))
    assert obs["observation"][8] == pytest.approx(obs["observation"][1] * 2.0, rel=1e-6)
    assert env.unwrapped.compute_reward(obs["achieved_goal"], obs["desired_goal"], {}) == reward
