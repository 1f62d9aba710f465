"""Train RLlib PPO (new API stack) on a diffdrive-gym id, the native vector env per runner.

    python scripts/train_rllib.py --out runs/rllib                        # local Ray, YAML
    python scripts/train_rllib.py --timesteps 20000 --num-env-runners 1 --out /tmp/r
    python scripts/train_rllib.py --env-config '{"motor_constant_range": [0.9, 1.1]}' ...
    python scripts/train_rllib.py --address 10.0.0.1:6379 --num-env-runners 8 --out DIR
    python scripts/train_rllib.py --restore runs/rllib/checkpoint --timesteps 50000 ...

Needs Ray: run it in the rllib venv (``nox -s rllib`` creates ``.nox/rllib``;
``pip install -e ".[rllib]"`` elsewhere). ``--env-config`` (JSON) maps one to one onto
the env constructor's keywords; unknown keys fail before Ray starts. Without
``--address`` a local Ray with ``--num-cpus`` CPUs starts (default: runners + 1); with it,
a missing cluster token (``~/.ray/auth_token`` or ``RAY_AUTH_TOKEN_PATH``, Ray's token
authentication) is an error (exit 2) before Ray starts.

Writes to --out: ``checkpoint/`` (an RLlib Algorithm checkpoint; the last one, replaced
atomically every ``--checkpoint-every`` iterations), ``summary.json`` (env steps, wall
time s, steps/s, iterations, the last episode return and mean |e| m, the settings) and
``progress.jsonl`` (one line per iteration). Defaults from
``diffdrive_gym/integrations/rllib_ppo.yml``.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
import time
from pathlib import Path
from typing import Any

# One intra-op thread by default (2-core machines: torch's default makes RLlib 3-4x
# slower); set before torch / numpy import anything. The user's own values win.
for _var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
    os.environ.setdefault(_var, "1")
os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")

import diffdrive_gym  # noqa: E402
from diffdrive_gym.integrations import rllib as drl  # noqa: E402

STEPS_KEY = "num_env_steps_sampled_lifetime"


def parse_json_object(text: str) -> dict[str, Any]:
    """``--env-config`` / ``--runner-resources``: a JSON object."""
    try:
        value = json.loads(text)
    except json.JSONDecodeError as error:
        raise argparse.ArgumentTypeError(f"not JSON: {error}") from None
    if not isinstance(value, dict):
        raise argparse.ArgumentTypeError(f"expected a JSON object, got {text!r}")
    return value


def positive_int(text: str) -> int:
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {value}")
    return value


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    hp_defaults = drl.load_hyperparams()
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", default=diffdrive_gym.ENV_ID, help="a registered id")
    parser.add_argument("--env-config", type=parse_json_object, default={},
                        help="JSON object of env constructor keywords")
    parser.add_argument("--address", default=None,
                        help="join this Ray cluster (host:port or 'auto'; its token in "
                             "~/.ray/auth_token or RAY_AUTH_TOKEN_PATH); else start one")
    parser.add_argument("--node-ip-address", default=None,
                        help="this driver's IP as the cluster knows it (multi-NIC hosts, "
                             "loopback test clusters); default: Ray's guess")
    parser.add_argument("--num-cpus", type=int, default=None,
                        help="CPUs of the local Ray (no --address); default runners + 1")
    parser.add_argument("--num-env-runners", type=int,
                        default=int(hp_defaults.get("num_env_runners", 2)))
    parser.add_argument("--envs-per-runner", type=positive_int,
                        default=int(hp_defaults.get("envs_per_runner", 64)))
    parser.add_argument("--timesteps", type=float,
                        default=float(hp_defaults.get("timesteps", 1e6)),
                        help="env steps to sample in total (this run)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--hyperparams", type=Path, default=drl.DEFAULT_HYPERPARAMS)
    parser.add_argument("--route", choices=drl.ENV_ROUTES, default="module",
                        help="how workers find the env (see diffdrive_gym.integrations.rllib)")
    parser.add_argument("--runner-resources", type=parse_json_object, default={},
                        help='custom Ray resources per env runner, e.g. {"worker_node": 1}')
    parser.add_argument("--restore", type=Path, default=None,
                        help="an Algorithm checkpoint to continue training from")
    parser.add_argument("--checkpoint-every", type=positive_int, default=10,
                        help="iterations between checkpoints (and one at the end)")
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args(argv)
    if args.num_env_runners < 0:
        parser.error(f"--num-env-runners must be >= 0, got {args.num_env_runners}")
    if args.timesteps <= 0:
        parser.error(f"--timesteps must be > 0, got {args.timesteps}")
    return args


def save_checkpoint(algo: Any, path: Path) -> Path:
    """``algo.save`` into a temporary directory, then swap it in for ``path``."""
    tmp = path.with_name(f".{path.name}.tmp")
    old = path.with_name(f".{path.name}.old")
    for stale in (tmp, old):
        shutil.rmtree(stale, ignore_errors=True)
    algo.save(str(tmp.resolve()))
    if path.exists():
        path.rename(old)
    tmp.rename(path)
    shutil.rmtree(old, ignore_errors=True)
    return path


def scalar_metrics(result: dict[str, Any]) -> dict[str, float]:
    """The numbers of one ``algo.train()`` result worth keeping (env steps, return, |e|)."""
    runners = result.get("env_runners", {})
    keep = {}
    for key in (STEPS_KEY, "episode_return_mean", "episode_len_mean",
                "mean_abs_cross_track_error", "motor_constant_min", "motor_constant_max",
                "num_episodes_lifetime"):
        if key in runners:
            keep[key] = float(runners[key])
    keep["iteration"] = int(result.get("training_iteration", 0))
    keep["time_this_iter_s"] = float(result.get("time_this_iter_s", 0.0))
    return keep


def train(args: argparse.Namespace) -> dict[str, Any]:
    """Run the training described by ``args``; returns the summary (also written)."""
    import ray

    env_config = drl.check_env_config(args.env, args.env_config)  # before Ray starts
    hyperparams = drl.load_hyperparams(args.hyperparams, args.env)
    drl.small_machine_threads(int(os.environ["OMP_NUM_THREADS"]))
    args.out.mkdir(parents=True, exist_ok=True)
    init: dict[str, Any] = {"runtime_env": drl.runtime_env(args.route),
                            "include_dashboard": False, "log_to_driver": True}
    if args.address:  # a running cluster: Ray refuses num_cpus for it
        init["address"] = args.address
    else:
        init["num_cpus"] = args.num_cpus or args.num_env_runners + 1
    if args.node_ip_address:
        init["_node_ip_address"] = args.node_ip_address
    owns_ray = not ray.is_initialized()  # else: a caller's Ray (a notebook, the tests)
    if owns_ray:
        ray.init(**init)
    try:
        config = drl.ppo_config(args.env, env_config, num_env_runners=args.num_env_runners,
                                envs_per_runner=args.envs_per_runner, seed=args.seed,
                                hyperparams=hyperparams, route=args.route,
                                runner_resources=args.runner_resources)
        algo = config.build_algo()
        if args.restore is not None:
            algo.restore_from_path(str(args.restore.resolve()))
        start_steps = _lifetime_steps(algo)
        budget = int(args.timesteps)
        progress = args.out / "progress.jsonl"
        start = time.perf_counter()
        steps, last = 0, {}
        with open(progress, "a") as log:
            while steps < budget:
                last = scalar_metrics(algo.train())
                steps = int(last.get(STEPS_KEY, 0)) - start_steps
                last["wall_s"] = time.perf_counter() - start
                log.write(json.dumps(last) + "\n")
                log.flush()
                print(f"iter {last['iteration']:4d}  steps {steps:9d}  "
                      f"return {last.get('episode_return_mean', float('nan')):7.2f}  "
                      f"|e| {last.get('mean_abs_cross_track_error', float('nan')):.4f} m  "
                      f"{last['wall_s']:7.1f} s", flush=True)
                if last["iteration"] % args.checkpoint_every == 0:
                    save_checkpoint(algo, args.out / "checkpoint")
        wall = time.perf_counter() - start
        checkpoint = save_checkpoint(algo, args.out / "checkpoint")
        summary = {
            **placement(algo),
            "env": args.env, "env_config": env_config, "route": args.route,
            "num_env_runners": args.num_env_runners, "envs_per_runner": args.envs_per_runner,
            "seed": args.seed, "address": args.address,
            "cluster_cpus": float(ray.cluster_resources().get("CPU", 0.0)),
            "restored_from": str(args.restore) if args.restore else None,
            "steps": steps, "lifetime_steps": steps + start_steps, "wall_s": wall,
            "steps_per_s": steps / wall if wall > 0 else float("nan"),
            "iterations": last.get("iteration", 0), "last": last,
            "checkpoint": str(checkpoint), "hyperparams": hyperparams,
        }
        (args.out / "summary.json").write_text(json.dumps(summary, indent=2, default=str))
        algo.stop()
        return summary
    finally:
        if owns_ray:
            ray.shutdown()


def _node_id(_runner: Any) -> str:
    """The Ray node id of the process this runs in (called inside each env runner)."""
    import ray

    return ray.get_runtime_context().get_node_id()


def placement(algo: Any) -> dict[str, Any]:
    """Where the remote env runners run, and the cluster's nodes (id, address, resources)."""
    import ray

    runners = algo.env_runner_group.foreach_env_runner(_node_id, local_env_runner=False)
    nodes = [{"node_id": n["NodeID"], "address": n["NodeManagerAddress"],
              "alive": bool(n["Alive"]), "resources": n["Resources"]} for n in ray.nodes()]
    return {"driver_node": ray.get_runtime_context().get_node_id(),
            "env_runner_nodes": list(runners), "nodes": nodes}


def _lifetime_steps(algo: Any) -> int:
    """Env steps sampled before this run (nonzero after ``--restore``)."""
    try:
        from ray.rllib.utils.metrics import ENV_RUNNER_RESULTS

        value = algo.metrics.peek((ENV_RUNNER_RESULTS, STEPS_KEY), default=0)
        return int(value)
    except Exception:  # noqa: BLE001 - older/newer metric layouts: count from zero
        return 0


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    try:  # env id and env_config, and the cluster's token, checked before Ray starts
        drl.check_env_config(args.env, args.env_config)
        if args.address:
            drl.check_cluster_token()
    except ValueError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    summary = train(args)
    print(json.dumps({k: summary[k] for k in ("steps", "wall_s", "steps_per_s",
                                               "iterations", "checkpoint")}, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
