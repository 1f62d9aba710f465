"""The classical agents: interface, the post's case, random starts, errors.

The post's case is K1 = 1, K2 = 0.99, starting on the line at rest: open loop drifts off
(the post's 2.5 m in 10 s), PID and LQR must hold it to a steady-state RMS
cross-track error <= 1 cm (last half of a 400-step episode) at v_ref +- 5 %.
"""

from __future__ import annotations

import subprocess
import sys
import time
import types
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import scipy.linalg

import agents
import diffdrive_gym  # noqa: F401 - registers DiffDriveLine-v0
from agents import AGENT_NAMES, make_agent
from agents.base import EnvSettings
from agents.lqr import LQRWeights, design, error_model

V_REF = 2.0
POST_CASE = {"motor_constants": (1.0, 0.99), "initial_pose": (0.0, 0.0, 0.0)}
CLASSICAL = ("open_loop", "pid", "lqr")


@pytest.fixture(scope="module")
def env() -> gym.Env:
    environment = gym.make("DiffDriveLine-v0")
    yield environment
    environment.close()


def run_episode(env: gym.Env, agent, seed: int = 0, options: dict | None = None) -> dict:
    """One episode (at most 400 steps); checks every action; returns its summary."""
    obs, info = env.reset(seed=seed, options=options)
    agent.reset()
    errors, speeds = [], []
    terminated = truncated = False
    while not (terminated or truncated):
        action = agent.act(obs)
        assert isinstance(action, np.ndarray) and action.dtype == np.float32
        assert action.shape == (2,) and np.all(np.abs(action) <= 1.0)
        obs, _, terminated, truncated, info = env.step(action)
        errors.append(info["cross_track_error"])
        speeds.append(info["speed"])
    half = len(errors) // 2
    return {
        "steps": len(errors), "terminated": terminated, "final_error": errors[-1],
        "rms": float(np.sqrt(np.mean(np.square(errors[half:])))),
        "mean_speed": float(np.mean(speeds[half:])),
    }


@pytest.mark.parametrize("name", CLASSICAL)
def test_agent_runs_a_full_episode(env: gym.Env, name: str) -> None:
    result = run_episode(env, make_agent(name), seed=3)
    assert result["steps"] >= 40  # open loop leaves the line early; the others drive 400


@pytest.mark.parametrize("name", ["pid", "lqr"])
def test_feedback_holds_the_post_case(env: gym.Env, name: str) -> None:
    result = run_episode(env, make_agent(name), options=POST_CASE)
    assert not result["terminated"] and result["steps"] == 400
    assert result["rms"] <= 0.01
    assert abs(result["mean_speed"] - V_REF) <= 0.05 * V_REF


def test_open_loop_drifts_off_in_the_post_case(env: gym.Env) -> None:
    result = run_episode(env, make_agent("open_loop"), options=POST_CASE)
    # K2 < K1: wheel 2 (left) turns faster, the robot veers right, y < 0, as in the post.
    assert result["terminated"] and result["final_error"] < -2.0
    assert result["steps"] < 400 and result["rms"] > 0.01


@pytest.mark.parametrize("name", ["pid", "lqr"])
@pytest.mark.parametrize("seed", [1, 4])
def test_feedback_converges_from_random_starts(env: gym.Env, name: str, seed: int) -> None:
    """Default randomisation: 0.5 m offsets, 0.3 rad headings, K in (0.95, 1.05)."""
    result = run_episode(env, make_agent(name), seed=seed)
    assert not result["terminated"]
    assert result["rms"] <= 0.01 and abs(result["final_error"]) < 1e-3
    assert abs(result["mean_speed"] - V_REF) <= 0.05 * V_REF


def test_open_loop_voltage_is_the_nominal_steady_state() -> None:
    agent = make_agent("open_loop", v_ref=1.5, v_max=20.0)
    action = agent.act(np.zeros(12, dtype=np.float32))
    np.testing.assert_allclose(action, 1.0 * 1.5 / 0.15 / 20.0, rtol=1e-6)  # K v_ref / r


@pytest.mark.parametrize("name", ["pid", "lqr"])
def test_reset_forgets_the_integrators(env: gym.Env, name: str) -> None:
    fresh, used = make_agent(name), make_agent(name)
    run_episode(env, used, seed=2)
    used.reset()
    obs, _ = env.reset(seed=5)
    for _ in range(20):
        action = fresh.act(obs)
        np.testing.assert_array_equal(used.act(obs), action)
        obs, *_ = env.step(action)


@pytest.mark.parametrize("name", CLASSICAL)
@pytest.mark.parametrize("obs", [np.zeros(11), np.zeros((2, 1, 12)), np.zeros((0, 12)),
                                 [np.nan] * 12, "obs"])
def test_act_rejects_bad_observations(name: str, obs) -> None:
    with pytest.raises(ValueError, match="obs"):
        make_agent(name).act(obs)


def test_make_agent_errors() -> None:
    with pytest.raises(ValueError, match="open_loop.*pid.*lqr.*ppo"):
        make_agent("mpc")
    with pytest.raises(ValueError, match="gain.*allowed"):
        make_agent("lqr", gain=3.0)
    with pytest.raises(ValueError, match="v_ref"):
        make_agent("pid", v_ref=-2.0)
    with pytest.raises(ValueError, match="hub_force"):
        make_agent("open_loop", hub_force="magic")
    with pytest.raises(ValueError, match="control_dt"):
        make_agent("lqr", control_dt=0.0)
    with pytest.raises(ValueError, match="lateral_p"):
        make_agent("pid", gains={"lateral_p": -1.0})
    with pytest.raises(ValueError, match="max_heading"):
        make_agent("pid", gains={"max_heading": 2.0})
    with pytest.raises(ValueError, match="gains.*lateral_gain.*allowed"):
        make_agent("pid", gains={"lateral_gain": 1.0})
    with pytest.raises(ValueError, match="weights must be"):
        make_agent("lqr", weights=[1.0, 2.0])
    with pytest.raises(ValueError, match="voltage"):
        make_agent("lqr", weights={"voltage": 0.0})
    with pytest.raises(ValueError, match="integral_band"):
        make_agent("lqr", integral_band=-1.0)


def test_ppo_is_imported_lazily(monkeypatch) -> None:
    fake = types.ModuleType("agents.ppo")

    class PPOAgent:
        def __init__(self, env=None, **kwargs) -> None:
            self.kwargs = kwargs

    fake.PPOAgent = PPOAgent
    monkeypatch.setitem(sys.modules, "agents.ppo", fake)
    agent = make_agent("ppo", v_ref=2.0)
    assert isinstance(agent, PPOAgent) and agent.kwargs == {"v_ref": 2.0}
    assert set(AGENT_NAMES) == {"open_loop", "pid", "lqr", "pure_pursuit", "ppo"}


def test_importing_the_agents_does_not_import_torch() -> None:
    code = ("import sys, agents, agents.pid, agents.lqr, agents.open_loop; "
            "assert 'torch' not in sys.modules, 'torch imported'")
    repo_root = Path(agents.__file__).resolve().parent.parent
    subprocess.run([sys.executable, "-c", code], check=True, cwd=repo_root)


def test_lqr_design_is_cached() -> None:
    make_agent("lqr")
    start = time.perf_counter()
    agent = make_agent("lqr")
    assert time.perf_counter() - start < 0.05
    assert agent.design is design(EnvSettings(), LQRWeights())


def test_discrete_design_stabilises_where_the_continuous_one_fails() -> None:
    """The DARE gain stabilises the sampled loop; the continuous LQR gain does not."""
    d = design(EnvSettings(), LQRWeights())
    assert np.max(np.abs(d.closed_loop_poles)) < 0.96
    a, b = error_model(d.model)
    r = 0.15
    c = np.array([[1.0, 0, 0, 0, 0, 0], [0, 0, r / 2, r / 2, 0, 0]])
    a_int = np.block([[a, np.zeros((6, 2))], [c, np.zeros((2, 2))]])
    b_int = np.vstack([b, np.zeros((2, 2))])
    weights = LQRWeights()
    p = scipy.linalg.solve_continuous_are(a_int, b_int, weights.q_matrix(), weights.r_matrix())
    continuous_gain = np.linalg.solve(weights.r_matrix(), b_int.T @ p)
    sampled = d.a_discrete - d.b_discrete @ continuous_gain
    assert np.max(np.abs(np.linalg.eigvals(sampled))) > 1.0
