"""Agents on batches: one agent acting on a vector env's (n, n_obs) observations is n
agents acting on one observation each, bit for bit, with memory per row.

The classical agents' per-row arithmetic never mixes rows (no BLAS: the LQR sums gain @ z
in z's order), and PPO's network runs compiled row by row (agents.network), so the
comparison is exact, not to a tolerance. PPO's compiled network against SB3's own
``predict`` (torch, whose matrix products sum in another order) agrees to float32
rounding: measured at most 2.1e-7 on the shipped line policy's 10,000 inputs of
``test_export.real_inputs`` (where it equals the exported C bit for bit); asserted <= 1e-6.
"""

from __future__ import annotations

import dataclasses

import gymnasium as gym
import numpy as np
import pytest

import diffdrive_gym  # noqa: F401 - registers the envs
from agents import AGENT_NAMES, make_agent
from agents.base import EnvSettings
from diffdrive_gym.tasks.tracking.task import LOW_COST_ROBOT

N = 5
ENVS = {  # the line with noise and two steps of latency, and the path task
    "line": ("DiffDriveLine-v1", {"observation_noise": LOW_COST_ROBOT["observation_noise"],
                                  "action_delay": 2}),
    "path": ("DiffDrivePath-v1", {}),
}


def lockstep(env_id: str, kwargs: dict, name: str, steps: int = 120) -> int:
    """A vector env of N robots driven by one batched agent, beside N single agents fed
    the same rows; some envs restart every 25 steps (reset_mask, then reset(rows) of the
    batched agent and reset() of those single agents). Asserts equal actions every step;
    returns how many actions were compared."""
    venv = gym.make_vec(env_id, num_envs=N, vectorization_mode="vector_entry_point",
                        autoreset_mode="Disabled", **kwargs)
    batched = make_agent(name, env=venv)
    singles = [make_agent(name, env=venv) for _ in range(N)]
    obs, _ = venv.reset(seed=3)
    batched.reset()
    for agent in singles:
        agent.reset()
    rng = np.random.default_rng(0)
    compared = 0
    for step in range(steps):
        actions = batched.act(obs)
        assert actions.dtype == np.float32 and actions.shape == (N, 2)
        expected = np.array([agent.act(row) for agent, row in zip(singles, obs, strict=True)])
        np.testing.assert_array_equal(actions, expected)
        compared += actions.size
        obs, _, terminated, truncated, _ = venv.step(actions)
        restart = terminated | truncated
        if step % 25 == 24:
            restart |= rng.random(N) < 0.5
        if restart.any():
            obs, _ = venv.reset(options={"reset_mask": restart})
            batched.reset(restart)
            for j in np.flatnonzero(restart):
                singles[j].reset()
    return compared


@pytest.mark.parametrize("task", sorted(ENVS))
@pytest.mark.parametrize("name", AGENT_NAMES)
def test_batched_agent_equals_one_agent_per_row(task: str, name: str) -> None:
    env_id, kwargs = ENVS[task]
    assert lockstep(env_id, kwargs, name) == 120 * N * 2


@pytest.mark.parametrize("name", ["lqr", "ppo"])
def test_acting_on_some_rows_leaves_the_others(name: str) -> None:
    """act(obs, rows): those rows act (and remember) as their single agents do; the other
    rows' memory is untouched, so they carry on as if nothing had happened."""
    env = gym.make("DiffDriveLine-v1")
    observations = []
    for seed in range(4):
        obs, _ = env.reset(seed=seed)
        rows = [obs]
        for _ in range(30):
            obs, *_ = env.step(np.array([0.4, 0.5], dtype=np.float32))
            rows.append(obs)
        observations.append(rows)
    observations = np.array(observations)  # (4 robots, 31 steps, 12)
    batched = make_agent(name, env=env)
    singles = [make_agent(name, env=env) for _ in range(4)]
    for t in range(31):
        if t % 3 == 1:  # robots 1 and 3 act alone
            got = batched.act(observations[[1, 3], t], rows=[1, 3])
            expected = [singles[j].act(observations[j, t]) for j in (1, 3)]
        else:
            got = batched.act(observations[:, t])
            expected = [singles[j].act(observations[j, t]) for j in range(4)]
        np.testing.assert_array_equal(got, np.array(expected))
    mask = np.array([False, True, False, False])
    np.testing.assert_array_equal(batched.act(observations[1, 5], rows=mask),
                                  singles[1].act(observations[1, 5]))


@pytest.mark.parametrize("env_id", ["DiffDrivePath-v1", "DiffDriveParking-v0",
                                    "DiffDriveParkingFlat-v0"])
def test_decode_of_a_batch_is_decode_of_each_row(env_id: str) -> None:
    """The task's decoder on a vector env's batch (a Dict of (n, k) arrays for the goal
    env) gives each row's single decode in every field, bit for bit."""
    venv = gym.make_vec(env_id, num_envs=3, vectorization_mode="vector_entry_point")
    decoder = EnvSettings.from_env(venv).decoder
    venv.reset(seed=0)
    obs = venv.step(np.tile(np.array([0.3, 0.6], dtype=np.float32), (3, 1)))[0]
    batch = decoder(obs)
    for j in range(3):
        row = ({key: value[j] for key, value in obs.items()} if isinstance(obs, dict)
               else obs[j])
        one = decoder(row)
        assert one.wheel_rates.shape == (2,) and isinstance(one.speed, float)
        for field in dataclasses.fields(one):
            single, batched = getattr(one, field.name), getattr(batch, field.name)
            if field.name == "values":
                assert {k: v[j] for k, v in batched.items()} == single
            elif field.name == "curvature_preview":
                np.testing.assert_array_equal(batched[0], single[0])
                np.testing.assert_array_equal(batched[1][j], single[1])
            elif single is None:
                assert batched is None
            else:
                np.testing.assert_array_equal(batched[j], single)
    venv.close()


def test_batch_size_and_rows_are_checked() -> None:
    agent = make_agent("lqr")
    agent.act(np.zeros((3, 12)))
    with pytest.raises(ValueError, match="reset"):
        agent.act(np.zeros((2, 12)))  # another batch without reset()
    with pytest.raises(ValueError, match="rows must be in 0..2"):
        agent.reset([3])
    with pytest.raises(ValueError, match="mask must have shape"):
        agent.reset(np.array([True, False]))
    with pytest.raises(ValueError, match="2 row"):
        agent.act(np.zeros((2, 12)), rows=[0])
    with pytest.raises(ValueError, match="row indices or a boolean mask"):
        agent.reset([0.5])
    agent.reset()
    assert agent.act(np.zeros((2, 12))).shape == (2, 2)  # after reset(): any batch size
    with pytest.raises(ValueError, match="act on the whole batch first"):
        make_agent("pid").act(np.zeros(12), rows=[0])


def test_compiled_network_equals_sb3_predict_to_float32() -> None:
    """The shipped line and path policies on the inputs of real episodes: the compiled
    network against SB3's deterministic predict (torch) on the same normalised inputs."""
    import torch

    torch.set_num_threads(1)
    for env_id in ("DiffDriveLine-v1", "DiffDrivePath-v1"):
        env = gym.make(env_id)
        agent = make_agent("ppo", env=env)
        assert agent.network is not None
        inputs = []
        for seed in range(3):
            obs, _ = env.reset(seed=seed)
            agent.reset()
            for _ in range(200):
                action = agent.act(obs)
                inputs.append(agent.last_input)
                obs, _, terminated, truncated, _ = env.step(action)
                if terminated or truncated:
                    break
        inputs = np.array(inputs, dtype=np.float32)
        predicted, _ = agent.model.predict(agent.normalize(inputs), deterministic=True)
        compiled = agent.network(inputs)
        difference = np.abs(compiled - np.clip(predicted, -1, 1)).max()
        assert difference <= 1e-6, (env_id, difference)
        assert np.abs(compiled).max() > 0.1  # not a trivial policy


@pytest.mark.parametrize("name", ["lqr", "pure_pursuit", "ppo"])
def test_batched_evaluation_is_the_episodes_run_one_by_one(name: str) -> None:
    """evaluate.run_episodes (one vector env, one batched agent) gives each episode of
    the path set exactly as run_episode does alone on the single env."""
    from diffdrive_zoo import evaluate

    episodes = evaluate.path_evaluation_set(2)[::2]  # circle, figure-eight, sine, random
    env = gym.make("DiffDrivePath-v0")
    together = evaluate.run_episodes("DiffDrivePath-v0", make_agent(name, env=env), episodes)
    alone = [evaluate.run_episode(env, make_agent(name, env=env), *episode)
             for episode in episodes]
    for a, b in zip(together, alone, strict=True):
        for field in ("t", "pose", "cross_track_error", "speed", "actions", "rewards",
                      "progress", "reference"):
            np.testing.assert_array_equal(getattr(a, field), getattr(b, field), field)
        assert (a.name, a.terminated) == (b.name, b.terminated)


def test_batched_episodes_of_different_lengths() -> None:
    """Open loop leaves the line at different times: each batched episode ends where its
    single run ends (terminated), the others run on to the time limit."""
    from diffdrive_zoo import evaluate

    episodes = [(label, options, 0) for label, options in evaluate.evaluation_set(5)]
    env = gym.make("DiffDriveLine-v0")
    together = evaluate.run_episodes("DiffDriveLine-v0", make_agent("open_loop", env=env),
                                     episodes)
    alone = [evaluate.run_episode(env, make_agent("open_loop", env=env), *e) for e in episodes]
    lengths = {len(run.t) for run in alone}
    assert len(lengths) > 1  # the set really has episodes of different lengths
    for a, b in zip(together, alone, strict=True):
        np.testing.assert_array_equal(a.pose, b.pose)
        assert a.terminated == b.terminated
