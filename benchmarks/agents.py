"""``agents``: each controller's time per ``act(obs)`` against one env step."""

from __future__ import annotations

import numpy as np

import diffdrive_gym
from benchmarks.harness import Context, median_seconds, section


@section("agents", "controllers: time per act(obs) against one env step")
def bench_agents(ctx: Context) -> None:
    import gymnasium as gym

    from agents import AGENT_NAMES, make_agent

    report = ctx.report
    env = gym.make(diffdrive_gym.ENV_ID).unwrapped
    obs, _ = env.reset(seed=0)
    action = np.array([0.5, 0.5], dtype=np.float32)
    step = median_seconds(lambda: env.step(action), ctx.repeats(2001, 501), warmup=True)
    report.value("env.step (single env)", step, "s")
    for name in AGENT_NAMES:
        agent = make_agent(name)
        agent.reset()
        act = median_seconds(lambda agent=agent: agent.act(obs), ctx.repeats(2001, 501),
                             warmup=True)
        report.value(f"{name}.act", act, "s")
        report.ratio(f"{name}: 1 ms / act", 1e-3, act, baseline="target: act < 1 ms",
                     target=1.0 if name == "ppo" else None)




BATCH = 32  # the shipped recipe's n_envs


@section("batched", "agents on a batch (32 robots): one act(obs (32, n_obs)) vs 32 act(obs)")
def bench_batched(ctx: Context) -> None:
    """Each agent acting on a vector env's 32 observations at once against 32 agents each
    acting on one (the same actions: checked), and PPO's compiled network against SB3's
    ``predict``, per call of one observation."""
    import gymnasium as gym
    import torch

    from agents import AGENT_NAMES, make_agent

    torch.set_num_threads(1)
    report = ctx.report
    venv = gym.make_vec("DiffDriveLine-v1", num_envs=BATCH,
                        vectorization_mode="vector_entry_point")
    obs, _ = venv.reset(seed=0)
    for _ in range(20):  # off the start: integrators and histories are running
        obs, *_ = venv.step(np.full((BATCH, 2), 0.45, dtype=np.float32))
    repeats = ctx.repeats(301, 51)
    for name in AGENT_NAMES:
        batched = make_agent(name, env=venv)
        singles = [make_agent(name, env=venv) for _ in range(BATCH)]
        together = batched.act(obs)
        alone = np.array([agent.act(row) for agent, row in zip(singles, obs, strict=True)])
        if not np.array_equal(together, alone):
            raise RuntimeError(f"{name}: the batched agent differs from one agent per robot")
        batch = median_seconds(lambda a=batched: a.act(obs), repeats)
        looped = median_seconds(
            lambda s=singles: [a.act(row) for a, row in zip(s, obs, strict=True)], repeats)
        report.value(f"{name}: act on the batch", batch, "s", f"{batch / BATCH * 1e6:.1f} us "
                     "per robot")
        report.ratio(f"{name}: 32 single acts / one batched act", looped, batch,
                     baseline="one agent per robot, one observation each, same actions")
    ppo = make_agent("ppo", env=gym.make("DiffDriveLine-v1"))
    ppo.act(obs[0])
    inputs = ppo.normalize(ppo.last_input[None])
    network = median_seconds(lambda: ppo.network(ppo.last_input[None]), ctx.repeats(2001, 501))
    predict = median_seconds(lambda: ppo.model.predict(inputs, deterministic=True),
                             ctx.repeats(2001, 501))
    report.value("PPO network, compiled (agents.network), 1 input", network, "s")
    report.value("PPO network, SB3 predict (torch), 1 input", predict, "s")
    report.ratio("PPO network: SB3 predict / compiled", predict, network,
                 baseline="SB3's deterministic predict of the same policy (agrees to 2e-7)")
