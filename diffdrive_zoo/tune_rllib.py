"""A Ray Tune grid over PPO's learning rate and one env_config key (RLlib, native vector env).

    python scripts/tune_rllib.py --out runs/tune                          # defaults below
    python scripts/tune_rllib.py --lr 3e-4 1e-3 --env-key motor_constant_range \
        --env-values '[0.95, 1.05]' '[0.9, 1.1]' --timesteps 200000 --out runs/tune
    python scripts/tune_rllib.py --address auto --max-concurrent 8 ...   # on a cluster

The second axis is any env constructor keyword (``--env-key``, values as JSON); the
default is the first of ``DEFAULT_ENV_AXES`` the env accepts: the reward weight
``track_weight`` for the diffdrive-gym tasks. Trials run in
parallel as the cluster's CPUs allow (each trial: 1 CPU for its driver + one per env
runner; ``--num-env-runners 0`` samples in the trial's own process: 1 CPU a trial).

Writes to --out: ``results.md`` and ``results.json`` (one row per trial: lr, the env
value, env steps, episode return, mean |e| m, the K1, K2 range its episodes drew
(N m/A, proof the value reached the env), wall time s), ``best_checkpoint/`` (the best
trial's last checkpoint by episode return, usable with ``make_agent("rllib", ...)`` and
``evaluate.py --rllib-checkpoint``) and ``tune/`` (Tune's own experiment directory).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
from pathlib import Path
from typing import Any

for _var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
    os.environ.setdefault(_var, "1")
os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")

import diffdrive_gym  # noqa: E402
from diffdrive_gym.integrations import rllib as drl  # noqa: E402

DEFAULT_ENV_AXES: tuple[tuple[str, list[Any]], ...] = (
    ("track_weight", [0.5, 0.6, 0.7]),  # a reward weight (a task setting; + heading_weight <= 1)
    ("motor_constant_range", [[0.95, 1.05], [0.9, 1.1]]),
)
METRIC = "env_runners/episode_return_mean"
STEPS = "env_runners/num_env_steps_sampled_lifetime"


def default_env_axis(env_id: str) -> tuple[str, list[Any]]:
    """The first ``DEFAULT_ENV_AXES`` entry the env's constructor accepts."""
    keys = drl.env_constructor_keys(env_id)
    for key, values in DEFAULT_ENV_AXES:
        if key in keys:
            return key, values
    raise ValueError(f"none of {[k for k, _ in DEFAULT_ENV_AXES]} is an env_config key of "
                     f"{env_id!r}; give --env-key and --env-values")


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", default=diffdrive_gym.ENV_ID)
    parser.add_argument("--lr", type=float, nargs="+", default=[3e-4, 1e-3])
    parser.add_argument("--env-key", default=None, help="env constructor keyword to sweep")
    parser.add_argument("--env-values", nargs="+", type=json.loads, default=None,
                        help="its values, each JSON (e.g. 0.7 or '[0.9, 1.1]')")
    parser.add_argument("--env-config", type=json.loads, default={},
                        help="fixed env constructor keywords for every trial (JSON)")
    parser.add_argument("--timesteps", type=float, default=100_000, help="env steps a trial")
    parser.add_argument("--num-env-runners", type=int, default=0)
    parser.add_argument("--envs-per-runner", type=int, default=64)
    parser.add_argument("--max-concurrent", type=int, default=0,
                        help="trials at once (0: as many as the CPUs allow)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--hyperparams", type=Path, default=drl.DEFAULT_HYPERPARAMS)
    parser.add_argument("--address", default=None, help="join this Ray cluster")
    parser.add_argument("--num-cpus", type=int, default=None, help="local Ray's CPUs")
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args(argv)
    if (args.env_key is None) != (args.env_values is None):
        parser.error("--env-key and --env-values go together")
    return args


def sweep_axes(args: argparse.Namespace) -> tuple[str, list[Any]]:
    """The env axis, its key validated (ValueError listing allowed keys) before Ray."""
    key, values = (args.env_key, args.env_values) if args.env_key else \
        default_env_axis(args.env)
    for value in values:
        drl.check_env_config(args.env, {**args.env_config, key: value})
    return key, values


def run(args: argparse.Namespace) -> list[dict[str, Any]]:
    """Run the grid; returns the result rows (also written to --out)."""
    import ray
    from ray import tune

    key, values = sweep_axes(args)
    hyperparams = drl.load_hyperparams(args.hyperparams, args.env)
    hyperparams.pop("lr", None)
    config = drl.ppo_config(args.env, {**args.env_config, key: values[0]},
                            num_env_runners=args.num_env_runners,
                            envs_per_runner=args.envs_per_runner, seed=args.seed,
                            hyperparams=hyperparams)
    param_space = config.to_dict()
    param_space["lr"] = tune.grid_search(list(args.lr))
    param_space["env_config"] = {**args.env_config, key: tune.grid_search(list(values))}
    out = args.out.resolve()
    out.mkdir(parents=True, exist_ok=True)
    init: dict[str, Any] = {"runtime_env": drl.runtime_env(), "include_dashboard": False}
    init.update({"address": args.address} if args.address else
                {"num_cpus": args.num_cpus or os.cpu_count() or 1})
    owns_ray = not ray.is_initialized()  # else: a caller's Ray (the tests)
    if owns_ray:
        ray.init(**init)
    try:
        tuner = tune.Tuner(
            config.algo_class,  # not "PPO": the name makes Tune import every algorithm
            param_space=param_space,
            tune_config=tune.TuneConfig(max_concurrent_trials=args.max_concurrent or None),
            run_config=tune.RunConfig(
                name="tune", storage_path=str(out), verbose=1,
                stop={STEPS: int(args.timesteps)},
                checkpoint_config=tune.CheckpointConfig(checkpoint_at_end=True,
                                                        num_to_keep=1)),
        )
        grid = tuner.fit()
        rows = []
        for result in grid:
            metrics = result.metrics or {}
            runners = metrics.get("env_runners", {})
            rows.append({
                "lr": result.config["lr"], key: result.config["env_config"][key],
                "steps": int(runners.get("num_env_steps_sampled_lifetime", 0)),
                "episode_return_mean": float(runners.get("episode_return_mean", float("nan"))),
                "mean_abs_cross_track_error_m": float(
                    runners.get("mean_abs_cross_track_error", float("nan"))),
                "motor_constants_seen": [float(runners.get("motor_constant_min", float("nan"))),
                                         float(runners.get("motor_constant_max", float("nan")))],
                "wall_s": float(metrics.get("time_total_s", float("nan"))),
                "error": repr(result.error) if result.error else None,
                "checkpoint": result.checkpoint.path if result.checkpoint else None,
            })
        ok = [row for row in rows if row["checkpoint"] and row["error"] is None]
        if ok:
            best = max(ok, key=lambda row: row["episode_return_mean"])
            target = out / "best_checkpoint"
            shutil.rmtree(target, ignore_errors=True)
            shutil.copytree(best["checkpoint"], target)
            best["best"] = True
        write_results(out, key, rows)
        return rows
    finally:
        if owns_ray:
            ray.shutdown()


def write_results(out: Path, key: str, rows: list[dict[str, Any]]) -> None:
    """``results.json`` and a Markdown ``results.md`` (best trial marked)."""
    (out / "results.json").write_text(json.dumps({"env_key": key, "trials": rows}, indent=2))
    lines = [f"| lr | {key} | env steps | episode return | mean \\|e\\| (cm) | wall (s) | |",
             "|---|---|---|---|---|---|---|"]
    for row in sorted(rows, key=lambda r: -r["episode_return_mean"]):
        lines.append(f"| {row['lr']:.3g} | {json.dumps(row[key])} | {row['steps']} | "
                     f"{row['episode_return_mean']:.1f} | "
                     f"{100 * row['mean_abs_cross_track_error_m']:.2f} | {row['wall_s']:.0f} | "
                     f"{'best' if row.get('best') else (row['error'] or '')} |")
    (out / "results.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    try:  # the env axis, and the cluster's token, checked before Ray starts
        sweep_axes(args)
        if args.address:
            drl.check_cluster_token()
    except ValueError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    run(args)
    return 0


if __name__ == "__main__":
    sys.exit(main())
