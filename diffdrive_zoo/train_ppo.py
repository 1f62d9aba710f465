"""Train PPO (stable-baselines3) on a diffdrive-gym env through the batched SB3 adapter.

    python scripts/train_ppo.py --out runs/ppo                 # DiffDriveLine-v0, YAML budget
    python scripts/train_ppo.py --env-id DiffDrivePath-v0 --out runs/ppo_path
    python scripts/train_ppo.py --timesteps 20000 --out /tmp/x # a quick check

Writes to --out: model.zip, vecnormalize.pkl (observation statistics, needed to run the
policy), model.json (what it was trained on: the agent refuses another env), best/
(EvalCallback's best model and its statistics), checkpoints/, tb/
(TensorBoard), evaluations.npz, train_summary.json (steps, wall time, steps/s). Every
file is written to a temporary name and renamed, so an interrupted run never leaves a
half-written model. Hyperparameters come from diffdrive_zoo/hyperparams/ppo.yml (RL Zoo format;
``env_kwargs`` are passed to the training and evaluation envs, e.g. reward weights, and
``learning_rate`` / ``clip_range`` may be ``lin_<initial>``, a linear decay to 0;
``vec_env_wrapper``, as in RL Zoo, wraps the env under VecNormalize, e.g.
``{diffdrive_gym.integrations.sb3.CommandHistory: {length: 3}}``).
"""

from __future__ import annotations

import argparse
import importlib
import json
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import torch
import yaml
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import CheckpointCallback, EvalCallback
from stable_baselines3.common.vec_env import VecEnv, VecMonitor, VecNormalize

import diffdrive_gym
from agents.ppo import metadata_path, training_metadata
from diffdrive_gym.cache import save_atomically, write_atomically
from diffdrive_gym.integrations.sb3 import DiffDriveVecEnv

DEFAULT_CONFIG = Path(__file__).resolve().with_name("hyperparams") / "ppo.yml"
"""The committed hyperparameters (RL Zoo format), shipped with the package."""
EVAL_SEED = 10_000  # the fixed evaluation episodes used during training


def load_hyperparams(path: Path, env_id: str = diffdrive_gym.ENV_ID) -> dict[str, Any]:
    """The env's entry of an RL-Zoo YAML file, with its string-encoded dicts evaluated."""
    with open(path) as handle:
        config = yaml.safe_load(handle)
    if env_id not in config:
        raise ValueError(f"{path} has no entry {env_id!r}; it has {sorted(config)}")
    hyperparams = dict(config[env_id])
    for key in ("policy_kwargs", "normalize", "env_kwargs"):
        if isinstance(hyperparams.get(key), str):
            hyperparams[key] = eval(hyperparams[key], {"dict": dict, "nn": torch.nn})  # noqa: S307
    for key in ("learning_rate", "clip_range"):
        if isinstance(hyperparams.get(key), str):
            hyperparams[key] = linear_schedule(hyperparams[key], key)
    return hyperparams


def linear_schedule(value: str, name: str = "learning_rate") -> Any:
    """RL Zoo's ``lin_<initial>``: the value falls linearly from initial to 0 over the run
    (SB3 calls it with the remaining progress, 1 -> 0)."""
    try:
        if not value.startswith("lin_"):
            raise ValueError
        initial = float(value[len("lin_"):])
    except ValueError:
        raise ValueError(f"{name} must be a number or 'lin_<number>', got {value!r}") from None

    def schedule(progress_remaining: float) -> float:
        return progress_remaining * initial

    return schedule


class FixedSetEvalCallback(EvalCallback):
    """EvalCallback whose evaluations all use the same seeded episodes."""

    def _on_step(self) -> bool:
        if self.eval_freq > 0 and self.n_calls % self.eval_freq == 0:
            self.eval_env.seed(EVAL_SEED)
        return super()._on_step()


WrapperSpec = tuple[type, dict[str, Any]]


def vec_env_wrappers(value: Any) -> list[WrapperSpec]:
    """RL Zoo's ``vec_env_wrapper`` value as (class, kwargs) pairs, outermost last: a
    "module.Class" string, a {"module.Class": kwargs} mapping, or a list of these."""
    if value is None:
        return []
    items = value if isinstance(value, list) else [value]
    wrappers: list[WrapperSpec] = []
    for item in items:
        if isinstance(item, str):
            name, kwargs = item, {}
        elif isinstance(item, dict) and len(item) == 1:
            ((name, kwargs),) = item.items()
            kwargs = dict(kwargs or {})
        else:
            raise ValueError("vec_env_wrapper must be 'module.Class', {'module.Class': "
                             f"{{kwargs}}}} or a list of these, got {item!r}")
        module, _, attribute = str(name).rpartition(".")
        try:
            cls = getattr(importlib.import_module(module), attribute) if module else None
        except ImportError:
            cls = None
        if not (isinstance(cls, type) and issubclass(cls, VecEnv)):
            raise ValueError(f"vec_env_wrapper {name!r} is not an importable SB3 VecEnv "
                             "wrapper class ('module.Class')")
        wrappers.append((cls, kwargs))
    return wrappers


def make_env(env_id: str, n_envs: int, normalize: dict | bool, training: bool,
             seed: int, env_kwargs: dict | None = None,
             wrappers: Sequence[WrapperSpec] = ()) -> VecNormalize:
    """The batched SB3 env (``env_kwargs``: the env's constructor arguments, such as
    reward weights), monitored, wrapped in ``wrappers`` (:func:`vec_env_wrappers`) and
    in VecNormalize."""
    venv = VecMonitor(DiffDriveVecEnv(n_envs, env_id=env_id, **(env_kwargs or {})))
    for cls, kwargs in wrappers:
        venv = cls(venv, **kwargs)
    venv.seed(seed)
    options = normalize if isinstance(normalize, dict) else {}
    if not normalize:
        options = {"norm_obs": False, "norm_reward": False}
    if not training:
        options = {**options, "norm_reward": False}
    return VecNormalize(venv, training=training, **options)


def train(args: argparse.Namespace) -> dict[str, Any]:
    hyperparams = load_hyperparams(args.config, args.env_id)
    n_envs = args.n_envs or int(hyperparams.pop("n_envs"))
    hyperparams.pop("n_envs", None)
    timesteps = int(args.timesteps or hyperparams.pop("n_timesteps"))
    hyperparams.pop("n_timesteps", None)
    normalize = hyperparams.pop("normalize", False)
    policy = hyperparams.pop("policy")
    env_kwargs = dict(hyperparams.pop("env_kwargs", None) or {})
    wrappers = vec_env_wrappers(hyperparams.pop("vec_env_wrapper", None))
    torch.set_num_threads(args.threads)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    env = make_env(args.env_id, n_envs, normalize, training=True, seed=args.seed,
                   env_kwargs=env_kwargs, wrappers=wrappers)
    eval_env = make_env(args.env_id, args.eval_episodes, normalize, training=False,
                        seed=EVAL_SEED, env_kwargs=env_kwargs, wrappers=wrappers)
    model = PPO(policy, env, seed=args.seed, device="cpu", verbose=0,
                tensorboard_log=str(out / "tb"), **hyperparams)
    eval_every = max(1, args.eval_every // n_envs)
    callbacks = [
        FixedSetEvalCallback(eval_env, n_eval_episodes=args.eval_episodes,
                             eval_freq=eval_every, best_model_save_path=str(out / "best"),
                             log_path=str(out), deterministic=True, verbose=0),
        CheckpointCallback(save_freq=max(1, args.checkpoint_every // n_envs),
                           save_path=str(out / "checkpoints"), name_prefix="ppo",
                           save_vecnormalize=True),
    ]
    start = time.perf_counter()
    model.learn(total_timesteps=timesteps, callback=callbacks,
                progress_bar=args.progress_bar)
    wall = time.perf_counter() - start
    save_atomically(model.save, out / "model.zip")
    save_atomically(env.save, out / "vecnormalize.pkl")
    metadata = training_metadata(env.venv, args.env_id)
    write_atomically(metadata_path(out / "model.zip"), json.dumps(metadata, indent=1) + "\n")
    summary = {
        "env_id": args.env_id, "timesteps": int(model.num_timesteps), "n_envs": n_envs,
        "seed": args.seed,
        "wall_time_s": wall, "steps_per_s": model.num_timesteps / wall,
        "best_mean_eval_reward": float(callbacks[0].best_mean_reward),
        "config": str(args.config), "torch_threads": args.threads,
        "env_kwargs": env_kwargs,
        "vec_env_wrapper": [{f"{cls.__module__}.{cls.__qualname__}": kwargs}
                            for cls, kwargs in wrappers],
    }
    write_atomically(out / "train_summary.json", json.dumps(summary, indent=2) + "\n")
    return summary


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env-id", default=diffdrive_gym.ENV_ID,
                        help="a registered diffdrive-gym id (its entry in --config)")
    parser.add_argument("--config", type=Path, default=DEFAULT_CONFIG)
    parser.add_argument("--timesteps", type=int, default=None, help="default: YAML n_timesteps")
    parser.add_argument("--n-envs", type=int, default=None, help="default: YAML n_envs")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", default="runs/ppo")
    parser.add_argument("--threads", type=int, default=1,
                        help="torch threads (1 leaves a core for the env on 2 cores)")
    parser.add_argument("--eval-every", type=int, default=50_000, help="env steps")
    parser.add_argument("--eval-episodes", type=int, default=16)
    parser.add_argument("--checkpoint-every", type=int, default=100_000, help="env steps")
    parser.add_argument("--no-progress-bar", dest="progress_bar", action="store_false")
    args = parser.parse_args(argv)
    for name in ("timesteps", "n_envs"):
        value = getattr(args, name)
        if value is not None and value < 1:
            parser.error(f"--{name.replace('_', '-')} must be >= 1, got {value}")
    return args


def main(argv: list[str] | None = None) -> int:
    summary = train(parse_args(argv))
    print(json.dumps(summary, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
