"""The move_to_pose agent: the polar-coordinate posture law on a wheel-rate loop parks the
robot within the task's tolerances from the task's starts, with mismatched motors it does
not know; it stops there, backs up to goals behind it, acts on one observation or a batch
(bit for bit the same), on the Dict and the flat ids, and refuses what it cannot read."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import diffdrive_gym  # noqa: F401 (registers the ids)
from agents import AGENT_NAMES, PARKING_AGENTS, make_agent
from agents.move_to_pose import MoveToPoseAgent, MoveToPoseGains

ENV_ID, FLAT_ID = "DiffDriveParking-v0", "DiffDriveParkingFlat-v0"
MISMATCHED = {"motor_constant_range": (0.9, 1.1)}  # wider than the task's own (0.95, 1.05)


def episode(env, agent, seed: int, options: dict | None = None) -> dict:
    """One episode: the info of its last step, its length, speeds and whether it ended by
    termination."""
    obs, info = env.reset(seed=seed, options=options)
    start = info["distance_to_goal"]
    agent.reset()
    speeds, positions = [], [info["pose"][:2]]
    terminated = truncated = False
    steps = 0
    while not (terminated or truncated):
        obs, _, terminated, truncated, info = env.step(agent.act(obs))
        steps += 1
        speeds.append(info["speed"])
        positions.append(info["pose"][:2])
    path = float(np.sum(np.linalg.norm(np.diff(positions, axis=0), axis=1)))
    return {"info": info, "steps": steps, "terminated": terminated, "speeds": speeds,
            "path_length": path, "start_distance": start}


def test_it_is_a_parking_agent() -> None:
    assert "move_to_pose" in PARKING_AGENTS and "move_to_pose" not in AGENT_NAMES
    agent = make_agent("move_to_pose", env=gym.make(ENV_ID))
    assert isinstance(agent, MoveToPoseAgent) and agent.gains == MoveToPoseGains()


@pytest.mark.parametrize("seed, motors", [
    (0, (1.0, 0.9)), (1, (1.1, 0.9)), (2, (0.9, 1.0)), (3, (1.05, 0.95)), (4, (0.9, 1.1)),
    (5, (1.1, 1.0))])
def test_it_parks_from_the_task_starts_under_mismatched_motors(seed: int, motors) -> None:
    """The task's start and goal (drawn from the seed), the motors given (hidden from the
    agent, which assumes K1 = K2 = 1)."""
    env = gym.make(ENV_ID)
    agent = make_agent("move_to_pose", env=env)
    run = episode(env, agent, seed, {"motor_constants": motors})
    info = run["info"]
    assert run["terminated"] and info["is_success"]  # the only way it ends early
    reasons = env.unwrapped.termination_reasons
    assert reasons[info["termination_reason"]] == "parked"
    assert info["distance_to_goal"] <= 0.05 and abs(info["heading_error"]) <= math.radians(5)
    assert abs(info["speed"]) < 0.02 and abs(info["yaw_rate"]) < 0.05
    assert run["steps"] <= 140  # 7 s for goals up to 4 m away (the median is about 3 s)
    assert 0.95 <= run["start_distance"] - 0.05 <= run["path_length"] <= 3 * run["start_distance"]


def test_it_parks_every_episode_of_a_batch_and_stops() -> None:
    """64 episodes of the task's start distribution at once: each succeeds, within 8 s,
    along a path no longer than 2.5x the straight line plus the turns in place."""
    n = 64
    venv = gym.make_vec(ENV_ID, n, vectorization_mode="vector_entry_point", **MISMATCHED)
    agent = make_agent("move_to_pose", env=venv)
    obs, info = venv.reset(seed=100)
    start = np.array(info["distance_to_goal"])
    success, length = np.zeros(n, bool), np.zeros(n)
    running = np.ones(n, bool)
    pose = np.array(info["pose"])
    for _ in range(160):
        obs, _, terminated, truncated, info = venv.step(agent.act(obs))
        length += np.where(running, np.linalg.norm(info["pose"][:, :2] - pose[:, :2], axis=1),
                           0.0)
        pose = np.array(info["pose"])
        ended = running & (terminated | truncated)
        success[ended] = info["is_success"][ended]
        running &= ~ended
        agent.reset(ended)
        if not running.any():
            break
    assert success.all(), f"{(~success).sum()} of {n} episodes did not park within 8 s"
    assert np.all(length <= 2.5 * start + 0.5)


def test_at_the_goal_it_stays_and_parks_at_once() -> None:
    env = gym.make(ENV_ID)
    agent = make_agent("move_to_pose", env=env)
    run = episode(env, agent, 0, {"goal": (1.0, 2.0, 0.5), "initial_pose": (1.0, 2.0, 0.5),
                                  "motor_constants": (0.9, 1.1)})
    assert run["steps"] == 1 and run["info"]["is_success"]


def test_a_goal_behind_is_reached_backwards() -> None:
    env = gym.make(ENV_ID)
    agent = make_agent("move_to_pose", env=env)
    run = episode(env, agent, 0, {"goal": (-2.0, 0.3, 0.0), "initial_pose": (0.0, 0.0, 0.0),
                                  "motor_constants": (1.05, 0.95)})
    assert run["info"]["is_success"]
    assert min(run["speeds"]) < -1.0 and max(run["speeds"]) < 0.05  # backwards all the way


def test_it_parks_on_the_flat_id_as_on_the_dict_one() -> None:
    options = {"goal": (2.5, -1.0, 2.0), "initial_pose": (0.0, 0.0, -0.4),
               "motor_constants": (0.92, 1.08)}
    runs = {}
    for env_id in (ENV_ID, FLAT_ID):
        env = gym.make(env_id)
        runs[env_id] = episode(env, make_agent("move_to_pose", env=env), 0, options)
        assert runs[env_id]["info"]["is_success"]
    # the same law from the same measurement up to float32 rounding: the same episode
    assert abs(runs[ENV_ID]["steps"] - runs[FLAT_ID]["steps"]) <= 2


@pytest.mark.parametrize("env_id", [ENV_ID, FLAT_ID, "DiffDriveParkingRandomized-v0"])
def test_a_batch_acts_as_one_agent_per_row_bit_for_bit(env_id: str) -> None:
    """A vector env's rows (episode j seeded 20 + j) with one batched agent, against single
    envs with an agent each: the same actions, bit for bit, through resets of some rows."""
    n, seeds = 5, [20 + j for j in range(5)]
    venv = gym.make_vec(env_id, n, vectorization_mode="vector_entry_point",
                        autoreset_mode=AutoresetMode.SAME_STEP, **MISMATCHED)
    batched = make_agent("move_to_pose", env=venv)
    obs, _ = venv.reset(seed=seeds)
    singles = [gym.make(env_id, **MISMATCHED) for _ in range(n)]
    agents = [make_agent("move_to_pose", env=env) for env in singles]
    single_obs = [env.reset(seed=seed)[0] for env, seed in zip(singles, seeds, strict=True)]
    restarts = 0
    for _ in range(120):
        actions = batched.act(obs)
        assert actions.shape == (n, 2) and actions.dtype == np.float32
        for j in range(n):
            action = agents[j].act(single_obs[j])
            assert action.shape == (2,) and action.dtype == np.float32
            np.testing.assert_array_equal(actions[j], action)
        obs, _, terminated, truncated, _ = venv.step(actions)
        ended = terminated | truncated
        for j in range(n):
            single_obs[j], _, term, trunc, _ = singles[j].step(actions[j])
            assert (term or trunc) == ended[j]
            if ended[j]:  # the vector env (SAME_STEP) has restarted row j
                single_obs[j], _ = singles[j].reset()
                agents[j].reset()
        batched.reset(ended)
        restarts += int(ended.sum())
    assert restarts >= 3  # through resets of some rows


def test_reset_of_some_rows_forgets_only_those() -> None:
    venv = gym.make_vec(ENV_ID, 3, vectorization_mode="vector_entry_point")
    obs, _ = venv.reset(seed=0)
    agent = make_agent("move_to_pose", env=venv)
    for _ in range(5):
        obs, *_ = venv.step(agent.act(obs))
    memory = {key: value.copy() for key, value in agent._memory.items()}
    agent.reset([1])
    for key, value in agent._memory.items():
        np.testing.assert_array_equal(value[[0, 2]], memory[key][[0, 2]])
        assert not np.any(value[1])
    agent.reset(np.array([True, False, False]))
    assert not np.any(agent._memory["speed"][0]) and agent._memory["speed"][2] != 0


@pytest.mark.parametrize("gains, field", [
    ({"k_beta": 1.0}, "k_beta"),
    ({"k_alpha": 2.0}, "k_alpha"),
    ({"k_rho": -1.0}, "k_rho"),
    ({"max_speed": float("nan")}, "max_speed"),
    ({"stop_fraction": 1.5}, "stop_fraction"),
    ({"k_gamma": 1.0}, "k_gamma"),
    ("fast", "gains"),
])
def test_bad_gains_name_the_field(gains, field: str) -> None:
    with pytest.raises(ValueError, match=field):
        make_agent("move_to_pose", env=gym.make(ENV_ID), gains=gains)


@pytest.mark.parametrize("obs, match", [
    (np.zeros(20), "Dict observation"),
    ({"observation": np.zeros(8), "achieved_goal": np.zeros(6)}, "Dict observation"),
    ({"observation": np.zeros(7), "achieved_goal": np.zeros(6), "desired_goal": np.zeros(6)},
     r"obs\['observation'\]"),
    ({"observation": np.zeros(8), "achieved_goal": np.full(6, np.nan),
      "desired_goal": np.zeros(6)}, r"obs\['achieved_goal'\]"),
    ({"observation": np.zeros((2, 8)), "achieved_goal": np.zeros((3, 6)),
      "desired_goal": np.zeros((2, 6))}, "rows"),
], ids=["flat_for_dict", "missing_key", "short", "nan", "ragged_batch"])
def test_bad_observations_raise(obs, match: str) -> None:
    agent = make_agent("move_to_pose", env=gym.make(ENV_ID))
    with pytest.raises(ValueError, match=match):
        agent.act(obs)


def test_bad_flat_observations_and_batches_raise() -> None:
    agent = make_agent("move_to_pose", env=gym.make(FLAT_ID))
    for bad in (np.zeros(11), np.zeros((2, 3, 12)), np.full(12, np.inf), "obs"):
        with pytest.raises(ValueError, match="obs must be 12 finite numbers"):
            agent.act(bad)
    agent.act(np.zeros((4, 12)))
    with pytest.raises(ValueError, match="call reset"):
        agent.act(np.zeros((3, 12)))
    with pytest.raises(ValueError, match="rows"):
        agent.reset([7])
    with pytest.raises(ValueError, match="rows"):
        agent.reset(["a"])
    agent.reset()
    assert agent.act(np.zeros((3, 12))).shape == (3, 2)


def test_it_refuses_the_tracking_tasks() -> None:
    for env in (None, gym.make("DiffDriveLine-v0"), gym.make("DiffDrivePath-v0")):
        with pytest.raises(ValueError, match="cannot run"):
            make_agent("move_to_pose", env=env)
