"""Train PPO (stable-baselines3) on a diffdrive-gym env through the batched SB3 adapter.

    diffdrive-zoo train-ppo --out runs/ppo                     # DiffDriveLine-v0, YAML budget
    diffdrive-zoo train-ppo --env-id DiffDrivePath-v0 --out runs/ppo_path
    diffdrive-zoo train-ppo --timesteps 20000 --out /tmp/x     # a quick check
    diffdrive-zoo train-ppo --resume runs/ppo                  # continue a killed run

(``python scripts/train_ppo.py`` in the repository, ``python -m diffdrive_zoo.train_ppo``.)
Writes to --out: model.zip, vecnormalize.pkl (observation statistics, needed to run the
policy), model.json (what it was trained on: the agent refuses another env), best/
(the best evaluated model with its statistics and JSON), checkpoints/ (the newest
--keep-checkpoints, each with its statistics, JSON and resume state), tb/ (TensorBoard),
evaluations.npz, train_args.json (the run's settings and hyperparameters, which --resume
reads) and train_summary.json (steps, wall time, steps/s). Every file is written to a
temporary name and renamed, so a killed run never leaves a half-written one; best/, each
checkpoint and model.zip each load as an agent (``make_agent("ppo", env=env,
model_path=...)``). A new run in a directory that holds an older one replaces its
checkpoints, best/ and evaluations.

--resume RUN_DIR continues from the newest complete checkpoint with the run's own
settings (``--timesteps`` may extend it): weights, optimiser, step count and so the
learning-rate schedule, VecNormalize statistics, the random generators, the training
env's robots and episodes, and the evaluation history; it ends where the uninterrupted
run would have, bit for bit on the same machine (see :mod:`diffdrive_zoo.checkpoints`).

Hyperparameters come from diffdrive_zoo/hyperparams/ppo.yml (RL Zoo format; ``env_kwargs``
are passed to the training and evaluation envs, e.g. reward weights, and
``learning_rate`` / ``clip_range`` may be ``lin_<initial>``, a linear decay to 0 that
stays at 0 in the last update, which SB3 runs past the budget; ``vec_env_wrapper``, as in
RL Zoo, wraps the env under VecNormalize, e.g.
``{diffdrive_gym.integrations.sb3.CommandHistory: {length: 3}}``).
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import json
import os
import shutil
import sys
import time
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

import torch
import yaml
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import VecEnv, VecMonitor, VecNormalize

import diffdrive_gym
from agents.ppo import STATS_NAME, training_metadata
from diffdrive_gym.cache import file_lock, remove_temporaries, write_atomically
from diffdrive_gym.integrations.sb3 import DiffDriveVecEnv
from diffdrive_zoo import checkpoints
from diffdrive_zoo.callbacks import (
    BEST_DIR,
    EVALUATIONS_FILE,
    RunCheckpointCallback,
    RunEvalCallback,
    TorchThreadsCallback,
)

DEFAULT_CONFIG = Path(__file__).resolve().with_name("hyperparams") / "ppo.yml"
"""The committed hyperparameters (RL Zoo format), shipped with the package."""
EVAL_SEED = 10_000  # the fixed evaluation episodes used during training


def default_update_threads() -> int:
    """Torch threads in PPO's gradient updates unless ``--update-threads`` says: two, or
    one on a one-core machine (the updates' 1024-row minibatches gain little from more)."""
    return min(2, os.cpu_count() or 1)


SETTINGS_FILE = "train_args.json"
"""The run's settings and YAML entry, written at its start; --resume reads them."""
SUMMARY_FILE = "train_summary.json"
LOCK_FILE = ".train.lock"


def read_entry(path: Path, env_id: str = diffdrive_gym.ENV_ID) -> dict[str, Any]:
    """The env's entry of an RL-Zoo YAML file, as written."""
    with open(path) as handle:
        config = yaml.safe_load(handle)
    if env_id not in config:
        raise ValueError(f"{path} has no entry {env_id!r}; it has {sorted(config)}")
    return dict(config[env_id])


def load_hyperparams(path: Path, env_id: str = diffdrive_gym.ENV_ID) -> dict[str, Any]:
    """The env's entry of an RL-Zoo YAML file, with its string-encoded dicts evaluated."""
    return parse_hyperparams(read_entry(path, env_id))


def parse_hyperparams(entry: Mapping[str, Any]) -> dict[str, Any]:
    """An RL-Zoo entry with its string-encoded dicts evaluated and ``lin_<x>`` strings
    turned into schedules."""
    hyperparams = dict(entry)
    for key in ("policy_kwargs", "normalize", "env_kwargs"):
        if isinstance(hyperparams.get(key), str):
            hyperparams[key] = eval(hyperparams[key], {"dict": dict, "nn": torch.nn})  # noqa: S307
    for key in ("learning_rate", "clip_range"):
        if isinstance(hyperparams.get(key), str):
            hyperparams[key] = linear_schedule(hyperparams[key], key)
    return hyperparams


def linear_schedule(value: str, name: str = "learning_rate") -> Any:
    """RL Zoo's ``lin_<initial>``: the value falls linearly from initial to 0 over the run
    (SB3 calls it with the remaining progress, 1 -> 0) and stays at 0: SB3 finishes the
    rollout that crosses the budget, where the remaining progress is negative (RL Zoo's
    own schedule goes negative there, and so did the learning rate of the last update)."""
    try:
        if not value.startswith("lin_"):
            raise ValueError
        initial = float(value[len("lin_"):])
    except ValueError:
        raise ValueError(f"{name} must be a number or 'lin_<number>', got {value!r}") from None

    def schedule(progress_remaining: float) -> float:
        return max(progress_remaining, 0.0) * initial

    return schedule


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


@contextlib.contextmanager
def run_lock(out: Path) -> Iterator[None]:
    """Hold ``out/.train.lock`` for the run: a second training in the same directory
    (which would interleave their checkpoints) is refused."""
    out.mkdir(parents=True, exist_ok=True)
    try:
        with file_lock(out / LOCK_FILE, wait=False):
            yield
    except BlockingIOError:
        raise SystemExit(f"train_ppo: another training is running in {out}") from None


SETTINGS = ("env_id", "timesteps", "n_envs", "seed", "eval_every", "eval_episodes",
            "checkpoint_every", "keep_checkpoints")
"""The arguments a run keeps when it is resumed (``--timesteps`` may be given again)."""


def run_settings(args: argparse.Namespace) -> dict[str, Any]:
    """The settings of a new run (YAML defaults filled in), or of the run --resume names
    (its train_args.json, with a new --timesteps if given)."""
    if args.resume is None:
        entry = read_entry(args.config, args.env_id)
        settings = {name: getattr(args, name) for name in SETTINGS}
        settings["timesteps"] = int(args.timesteps or entry["n_timesteps"])
        settings["n_envs"] = int(args.n_envs or entry["n_envs"])
        settings["threads"] = args.threads or 1
        settings["update_threads"] = args.update_threads or default_update_threads()
        return {**settings, "config": str(args.config), "entry": entry}
    path = Path(args.resume) / SETTINGS_FILE
    if not path.is_file():
        raise SystemExit(f"train_ppo: --resume {args.resume}: no {SETTINGS_FILE} there (not "
                         "a run directory of this train_ppo)")
    settings = json.loads(path.read_text())
    settings.setdefault("update_threads", settings["threads"])  # a run from before the split
    for name in ("timesteps", "threads", "update_threads"):
        if getattr(args, name) is not None:
            settings[name] = getattr(args, name)
    return settings


def start_afresh(out: Path) -> None:
    """Remove what an older run left in ``out`` that would mix with this one's."""
    for stale in (out / checkpoints.CHECKPOINT_DIR, out / BEST_DIR):
        shutil.rmtree(stale, ignore_errors=True)
    for name in (EVALUATIONS_FILE, SUMMARY_FILE):
        (out / name).unlink(missing_ok=True)


def train(args: argparse.Namespace) -> dict[str, Any]:
    """One training run (new, or resumed with ``args.resume``); its summary."""
    out = Path(args.resume or args.out)
    with run_lock(out):
        remove_temporaries(out)  # what a killed run was writing
        settings = run_settings(args)
        if args.resume is None:
            start_afresh(out)
            write_atomically(out / SETTINGS_FILE, json.dumps(settings, indent=1) + "\n")
        return run(settings, out, args)


def run(settings: Mapping[str, Any], out: Path, args: argparse.Namespace) -> dict[str, Any]:
    """Train with ``settings`` (:func:`run_settings`) in ``out``, from the newest complete
    checkpoint if ``args.resume``, and write the final model and the summary."""
    hyperparams = parse_hyperparams(settings["entry"])
    for key in ("n_envs", "n_timesteps"):
        hyperparams.pop(key, None)
    n_envs, timesteps, env_id = settings["n_envs"], settings["timesteps"], settings["env_id"]
    normalize = hyperparams.pop("normalize", False)
    policy = hyperparams.pop("policy")
    env_kwargs = dict(hyperparams.pop("env_kwargs", None) or {})
    wrappers = vec_env_wrappers(hyperparams.pop("vec_env_wrapper", None))
    threads = TorchThreadsCallback(settings["threads"], settings["update_threads"])
    torch.set_num_threads(settings["threads"])

    env = make_env(env_id, n_envs, normalize, training=True, seed=settings["seed"],
                   env_kwargs=env_kwargs, wrappers=wrappers)
    eval_env = make_env(env_id, settings["eval_episodes"], normalize, training=False,
                        seed=EVAL_SEED, env_kwargs=env_kwargs, wrappers=wrappers)
    metadata = training_metadata(env.venv, env_id)
    checkpoint_dir = out / checkpoints.CHECKPOINT_DIR
    checkpoint = checkpoints.newest_checkpoint(checkpoint_dir) if args.resume else None
    if checkpoint is None:
        if args.resume:
            print(f"train_ppo: no complete checkpoint in {checkpoint_dir}: starting at step 0")
        model = PPO(policy, env, seed=settings["seed"], device="cpu", verbose=0,
                    tensorboard_log=str(out / "tb"), **hyperparams)
    else:
        schedules = {key: hyperparams[key] for key in ("learning_rate", "clip_range")
                     if key in hyperparams}
        model = PPO.load(checkpoint.model, env=env, device="cpu", force_reset=False,
                         custom_objects={**schedules, "lr_schedule": None},
                         tensorboard_log=str(out / "tb"))
        state = checkpoints.read_state(checkpoint)
        if not checkpoints.restore_training_state(model, state):
            print("train_ppo: the checkpoint holds no env state: new episodes start")
        print(f"train_ppo: resuming {out} at step {model.num_timesteps} of {timesteps}")
    evaluation = RunEvalCallback(eval_env, out, metadata,
                                 n_eval_episodes=settings["eval_episodes"],
                                 eval_freq=max(1, settings["eval_every"] // n_envs),
                                 seed=EVAL_SEED)
    if checkpoint is not None:
        evaluation.restore(state["evaluation"], model.num_timesteps, n_envs)
    saver = RunCheckpointCallback(checkpoint_dir, settings["checkpoint_every"],
                                  settings["keep_checkpoints"], metadata, evaluation)
    resumed_from = int(model.num_timesteps) if checkpoint is not None else None
    start = time.perf_counter()
    model.learn(total_timesteps=timesteps - model.num_timesteps,
                callback=[threads, evaluation, saver], reset_num_timesteps=checkpoint is None,
                progress_bar=args.progress_bar)
    wall = time.perf_counter() - start
    checkpoints.save_policy(model, out / "model.zip", metadata, stats_path=out / STATS_NAME)
    summary = {
        "env_id": env_id, "timesteps": int(model.num_timesteps), "n_envs": n_envs,
        "seed": settings["seed"], "resumed_from": resumed_from,
        "wall_time_s": wall,
        "steps_per_s": (model.num_timesteps - (resumed_from or 0)) / wall,
        "best_mean_eval_reward": float(evaluation.best_mean_reward),
        "config": settings["config"], "torch_threads": settings["threads"],
        "torch_update_threads": settings["update_threads"],
        "env_kwargs": env_kwargs,
        "vec_env_wrapper": [{f"{cls.__module__}.{cls.__qualname__}": kwargs}
                            for cls, kwargs in wrappers],
    }
    write_atomically(out / SUMMARY_FILE, json.dumps(summary, indent=2) + "\n")
    return summary


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env-id", default=diffdrive_gym.ENV_ID,
                        help="a registered diffdrive-gym id (its entry in --config)")
    parser.add_argument("--config", type=Path, default=DEFAULT_CONFIG)
    parser.add_argument("--timesteps", type=int, default=None, help="default: YAML n_timesteps")
    parser.add_argument("--n-envs", type=int, default=None, help="default: YAML n_envs")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", default=None, help="run directory (default: runs/ppo)")
    parser.add_argument("--resume", default=None, metavar="RUN_DIR",
                        help="continue the run in RUN_DIR from its newest complete "
                             "checkpoint, with its own settings (--timesteps may extend it)")
    parser.add_argument("--threads", type=int, default=None,
                        help="torch threads while collecting rollouts (default 1, which "
                             "leaves a core for the env on 2 cores; a resumed run keeps its "
                             "own unless given: another count may change the result's last "
                             "bits)")
    parser.add_argument("--update-threads", type=int, default=None,
                        help="torch threads in the gradient updates, where the env is idle "
                             "(default 2, 1 on a one-core machine; a resumed run keeps its "
                             "own unless given)")
    parser.add_argument("--eval-every", type=int, default=50_000, help="env steps")
    parser.add_argument("--eval-episodes", type=int, default=16)
    parser.add_argument("--checkpoint-every", type=int, default=100_000, help="env steps")
    parser.add_argument("--keep-checkpoints", type=int, default=3,
                        help="how many of the newest checkpoints to keep")
    parser.add_argument("--no-progress-bar", dest="progress_bar", action="store_false")
    args = parser.parse_args(argv)
    for name in ("timesteps", "n_envs", "threads", "update_threads", "eval_every", "eval_episodes",
                 "checkpoint_every", "keep_checkpoints"):
        value = getattr(args, name)
        if value is not None and value < 1:
            parser.error(f"--{name.replace('_', '-')} must be >= 1, got {value}")
    if args.resume is not None:
        given = sorted(f"--{name.replace('_', '-')}" for name in (*SETTINGS, "config")
                       if name != "timesteps" and getattr(args, name) != parser.get_default(name))
        if given or args.out is not None:
            parser.error(f"--resume takes the run's own settings from RUN_DIR/{SETTINGS_FILE}; "
                         f"drop {given or ['--out']} (only --timesteps, --threads, "
                         "--update-threads and --no-progress-bar may be given)")
    elif args.out is None:
        args.out = "runs/ppo"
    return args


def main(argv: list[str] | None = None) -> int:
    summary = train(parse_args(argv))
    print(json.dumps(summary, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
