"""``training``: PPO training throughput of the shipped recipe (``DiffDriveLineRandomized-v1``
in ``diffdrive_zoo/hyperparams/ppo.yml``: the LQR residual), this tree against a named
baseline revision, and the residual wrapper alone.

- ``scripts/train_ppo.py --timesteps T`` of this tree and of ``BASELINE_REVISION`` (the
  revision issue 22 measured, whose ``LQRResidual`` ran one Python ``LQRAgent.act`` per
  env and step), each in a fresh process with its own recipe and defaults, interleaved;
  the figure is each run's ``steps_per_s`` (``model.learn``'s wall time, without
  start-up). Target: >= 2x. The baseline is extracted with ``git archive`` (a clone with
  its history is needed; ``--baseline-rev`` names another).
- The wrapper's cost per vector step: ``LQRResidual`` (one batched LQR) against one
  single-observation LQR agent per env (the previous wrapper's structure, with this
  tree's agents), on the same observations.
- What the recipe changed against the baseline (the YAML entry's keys, torch's threads),
  and whether the runs trained bitwise the same policy (weights and VecNormalize
  statistics): between the trees where the recipe is the same (a pure speed-up must not
  change what is learnt), and between this tree's repeated runs (training is
  deterministic). A changed recipe's result quality is not measured here: the robustness
  table of its seeds is (the comments of the YAML entry).
- Where a training step's time goes: the recipe's env stack (``train_ppo.make_env``:
  the diffdrive vector env, VecMonitor, the recipe's wrappers (the LQR residual and the
  command history), VecNormalize) per vector step,
  layer by layer, and its share of this tree's training time; the rest is SB3's policy,
  rollout buffer and gradient steps.
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from benchmarks.harness import (
    BASELINE_REVISION,
    REPO,
    Context,
    baseline_tree,
    median_seconds,
    section,
)

ENV_ID = "DiffDriveLineRandomized-v1"
TIMESTEPS = 65_536  # 8 rollouts of 8192 steps (the baseline's 32 x 256, this recipe's 128 x 64)
QUICK_TIMESTEPS = 16_384
CONFIG = Path("diffdrive_zoo") / "hyperparams" / "ppo.yml"


def train_rate(tree: Path, out: Path, timesteps: int) -> float:
    """steps/s of ``model.learn`` in ``tree``'s ``scripts/train_ppo.py`` (a fresh process
    with ``tree`` first on the path, one torch thread)."""
    env = {**os.environ, "PYTHONPATH": str(tree), "OMP_NUM_THREADS": "1"}
    subprocess.run([sys.executable, str(tree / "scripts" / "train_ppo.py"), "--env-id", ENV_ID,
                    "--timesteps", str(timesteps), "--out", str(out), "--no-progress-bar",
                    "--eval-every", str(10 * timesteps), "--checkpoint-every",
                    str(10 * timesteps)],
                   env=env, cwd=tree, check=True, capture_output=True, timeout=1800)
    return float(json.loads((out / "train_summary.json").read_text())["steps_per_s"])


def recipe_changes(base: Path, base_run: Path, new_run: Path) -> list[str]:
    """What differs between the baseline's recipe and this tree's: the keys of the YAML
    entry, and torch's threads in the gradient updates (from the runs' summaries; a
    baseline without the setting used its one thread count)."""
    from diffdrive_zoo.train_ppo import read_entry

    old, new = read_entry(base / CONFIG, ENV_ID), read_entry(REPO / CONFIG, ENV_ID)
    changes = [f"{key} {old.get(key)} -> {new.get(key)}" for key in sorted({*old, *new})
               if old.get(key) != new.get(key)]
    old_summary, new_summary = (json.loads((run / "train_summary.json").read_text())
                                for run in (base_run, new_run))
    threads = [summary.get("torch_update_threads", summary["torch_threads"])
               for summary in (old_summary, new_summary)]
    if threads[0] != threads[1]:
        changes.append(f"torch threads in the updates {threads[0]} -> {threads[1]}")
    return changes


def same_policy(first: Path, second: Path) -> bool:
    """Whether two runs' model.zip and vecnormalize.pkl hold bitwise the same policy."""
    from diffdrive_zoo.compare import difference, normalisation, policy_weights

    return all(difference(read(first / name), read(second / name))["bitwise_equal"]
               for read, name in ((policy_weights, "model.zip"),
                                  (normalisation, "vecnormalize.pkl")))


def wrapper_step_seconds(ctx: Context) -> tuple[float, float]:
    """Seconds per vector step of the LQR part of the residual wrapper: the batched LQR,
    and one LQR agent per env on the same observations (32 envs)."""
    from agents import make_agent
    from diffdrive_gym.integrations.sb3 import DiffDriveVecEnv

    venv = DiffDriveVecEnv(32, env_id=ENV_ID)
    venv.seed(0)
    obs = venv.reset()
    batched = make_agent("lqr", env=venv)
    singles = [make_agent("lqr", env=venv) for _ in range(venv.num_envs)]
    batched.act(obs)
    for agent, row in zip(singles, obs, strict=True):
        agent.act(row)
    if not np.array_equal(batched.act(obs), [a.act(r) for a, r in zip(singles, obs, strict=True)]):
        raise RuntimeError("the batched LQR differs from one LQR per env")
    repeats = ctx.repeats(301, 51)
    batch = median_seconds(lambda: batched.act(obs), repeats)
    looped = median_seconds(lambda: [a.act(r) for a, r in zip(singles, obs, strict=True)],
                            repeats)
    return batch, looped


def env_stack_seconds(ctx: Context) -> tuple[dict[str, float], int]:
    """Seconds per vector step of each layer of the recipe's training env (zero actions),
    innermost first, each including the layers inside it; and the number of envs."""
    from stable_baselines3.common.vec_env import VecEnv

    from diffdrive_zoo import train_ppo

    hyperparams = train_ppo.load_hyperparams(train_ppo.DEFAULT_CONFIG, ENV_ID)
    venv = train_ppo.make_env(ENV_ID, hyperparams["n_envs"], hyperparams["normalize"],
                              training=True, seed=0,
                              env_kwargs=hyperparams.get("env_kwargs"),
                              wrappers=train_ppo.vec_env_wrappers(
                                  hyperparams.get("vec_env_wrapper")))
    venv.reset()
    layers = []
    layer = venv
    while isinstance(layer, VecEnv):  # down to the diffdrive adapter (its venv is native)
        layers.append(layer)
        layer = getattr(layer, "venv", None)
    seconds = {}
    for layer in reversed(layers):
        actions = np.zeros((layer.num_envs, *layer.action_space.shape), dtype=np.float32)

        def step(layer=layer, actions=actions) -> None:
            layer.step_async(actions)
            layer.step_wait()

        seconds[type(layer).__name__] = median_seconds(step, ctx.repeats(301, 51))
    venv.close()
    return seconds, venv.num_envs


@section("training", "PPO on the shipped recipe (LQR residual): this tree vs the baseline revision")
def bench_training(ctx: Context) -> None:
    report = ctx.report
    batch, looped = wrapper_step_seconds(ctx)
    report.value("LQR of the residual wrapper, batched (32 envs)", batch, "s", "per vector step")
    report.value("one LQRAgent.act per env (32 calls)", looped, "s", "per vector step")
    report.ratio("LQR per vector step: per-env loop / batched", looped, batch,
                 baseline="one single-observation LQR per env, this tree's agents")
    stack, n_envs = env_stack_seconds(ctx)
    for name, seconds in stack.items():
        report.value(f"recipe's env stack up to {name}", seconds, "s", "per vector step")
    timesteps = QUICK_TIMESTEPS if ctx.quick else TIMESTEPS
    revision = ctx.options.get("baseline_rev") or BASELINE_REVISION
    with tempfile.TemporaryDirectory(prefix="diffdrive-train-bench-") as tmp:
        try:
            base = baseline_tree(revision, Path(tmp) / "baseline")
        except (OSError, subprocess.CalledProcessError) as error:
            report.note(f"no baseline revision {revision!r} here (git archive failed: "
                        f"{error}); the training comparison needs a clone with its history")
            return
        rates: dict[str, list[float]] = {"baseline": [], "this tree": []}
        start = time.perf_counter()
        for k in range(ctx.repeats(2, 1)):  # interleaved, so load changes hit both alike
            rates["baseline"].append(train_rate(base, Path(tmp) / f"base{k}", timesteps))
            rates["this tree"].append(train_rate(REPO, Path(tmp) / f"new{k}", timesteps))
        elapsed = time.perf_counter() - start
        runs = len(rates["baseline"])
        changes = recipe_changes(base, Path(tmp) / "base0", Path(tmp) / "new0")
        if changes:
            report.note(f"the recipe changed against {revision}: {'; '.join(changes)}")
        else:
            same = [same_policy(Path(tmp) / f"base{k}", Path(tmp) / f"new{k}")
                    for k in range(runs)]
            report.note(f"the same recipe as {revision}; trained policies (weights and "
                        f"normalisation) bitwise equal between the trees in {sum(same)} of "
                        f"{len(same)} pairs" + (": the same training, only faster"
                                                 if all(same) else ""))
        if runs > 1:
            repeated = [same_policy(Path(tmp) / "new0", Path(tmp) / f"new{k}")
                        for k in range(1, runs)]
            report.note(f"this tree's repeated runs trained bitwise the same policy in "
                        f"{sum(repeated)} of {len(repeated)}")
    old, new = statistics.median(rates["baseline"]), statistics.median(rates["this tree"])
    report.value(f"train_ppo.py {ENV_ID}, revision {revision}", old, "steps/s",
                 f"{timesteps} steps, runs {[round(r) for r in rates['baseline']]}")
    report.value(f"train_ppo.py {ENV_ID}, this tree", new, "steps/s",
                 f"runs {[round(r) for r in rates['this tree']]}; {elapsed:.0f} s in all")
    report.ratio("training speed: this tree / baseline", new, old,
                 baseline=f"revision {revision}, same machine, same run", target=2.0)
    share = list(stack.values())[-1] * new / n_envs  # env seconds per training second
    report.value("env stack's share of this tree's training time", 100.0 * share, "%",
                 "the rest: SB3's policy, rollout buffer and gradient steps")
