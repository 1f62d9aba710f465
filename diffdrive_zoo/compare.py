"""Compare a trained PPO policy with the one shipped for its env: bitwise, else by evaluation.

    diffdrive-zoo compare runs/ppo/model.zip                    # against the shipped policy
    diffdrive-zoo compare runs/ppo/model.zip --against other/model.zip --out outputs/compare

Says whether the network's weights and the VecNormalize statistics (the files
``make_agent("ppo", model_path=...)`` loads) are bitwise those of the other policy (by
default the one shipped for the env the model was trained on, ``agents.ppo.SHIPPED_POLICIES``
by its ``model.json``), and if not, how far apart they are and both policies' rows of the
evaluation table of their task (``evaluate.py``'s line set, DiffDriveLine-v0, or its path
set): same machine and versions give bitwise equal retrainings, another CPU gives close but
different ones. Writes compare.json and compare.md to --out if given. Exit status 0 either
way (2 for bad arguments).
"""

from __future__ import annotations

import argparse
import io
import json
import pickle
import sys
import zipfile
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import diffdrive_gym
from agents import make_agent
from agents.ppo import metadata_path, shipped_policy_files, stats_path_beside
from diffdrive_gym.cache import write_atomically
from diffdrive_zoo import evaluate


def policy_weights(model_path: Path) -> dict[str, np.ndarray]:
    """The policy network's tensors (SB3's ``policy.pth`` in the model zip), by name."""
    import torch

    with zipfile.ZipFile(model_path) as archive:
        state = torch.load(io.BytesIO(archive.read("policy.pth")), map_location="cpu")
    return {name: tensor.numpy() for name, tensor in state.items()}


def normalisation(stats_path: Path) -> dict[str, np.ndarray]:
    """What a VecNormalize pickle does to observations: mean, var, clip, epsilon."""
    with open(stats_path, "rb") as handle:
        normalizer = pickle.load(handle)
    return {"mean": np.asarray(normalizer.obs_rms.mean), "var": np.asarray(normalizer.obs_rms.var),
            "clip_obs": np.asarray(normalizer.clip_obs), "epsilon": np.asarray(normalizer.epsilon),
            "norm_obs": np.asarray(normalizer.norm_obs)}


def difference(a: dict[str, np.ndarray], b: dict[str, np.ndarray]) -> dict[str, Any]:
    """Bitwise equal?, how many arrays differ, the largest absolute difference."""
    if a.keys() != b.keys() or any(a[k].shape != b[k].shape for k in a):
        return {"bitwise_equal": False, "arrays": len(a), "arrays_differing": len(a),
                "largest_difference": float("inf")}
    differing = [k for k in a if not np.array_equal(a[k], b[k])]
    largest = max((float(np.max(np.abs(a[k].astype(np.float64) - b[k].astype(np.float64))))
                   for k in differing), default=0.0)
    return {"bitwise_equal": not differing, "arrays": len(a),
            "arrays_differing": len(differing), "largest_difference": largest}


def other_policy(model_path: Path) -> tuple[Path, Path, str]:
    """The shipped model and statistics for the env ``model_path`` was trained on."""
    path = metadata_path(model_path)
    if not path.is_file():
        raise SystemExit(f"compare: {path} is missing, so the env {model_path} was trained "
                         "on is unknown: give --against")
    env_id = json.loads(path.read_text())["env_id"]
    shipped_model, shipped_stats = shipped_policy_files(env_id)
    return shipped_model, shipped_stats, env_id


def evaluation_rows(models: dict[str, Path], n_random: int) -> tuple[str, dict[str, dict]]:
    """Each model's row of its task's evaluation table: (table in markdown, rows)."""
    task = json.loads(metadata_path(next(iter(models.values()))).read_text()).get("task")
    on_path = task == "PathTask"
    env = gym.make(evaluate.PATH_ENV_ID if on_path else diffdrive_gym.ENV_ID)
    run = evaluate.evaluate_agent_path if on_path else evaluate.evaluate_agent
    rows = {label: run(env, make_agent("ppo", env=env, model_path=path), n_random)[1]
            for label, path in models.items()}
    env.close()
    for row in rows.values():
        row.pop("per_episode", None)
    columns = evaluate.PATH_COLUMNS if on_path else evaluate.COLUMNS
    return evaluate.markdown_table(rows, columns), rows


def compare(model_path: Path, against: Path | None, n_random: int | None) -> dict[str, Any]:
    if against is None:
        other_model, other_stats, env_id = other_policy(model_path)
        label = "shipped"
    else:
        other_model, other_stats, env_id = against, stats_path_beside(against), None
        label = "other"
    report: dict[str, Any] = {
        "model": str(model_path), label: str(other_model), "env_id": env_id,
        "weights": difference(policy_weights(model_path), policy_weights(other_model)),
        "statistics": difference(normalisation(stats_path_beside(model_path)),
                                 normalisation(other_stats)),
    }
    report["bitwise_equal"] = (report["weights"]["bitwise_equal"]
                               and report["statistics"]["bitwise_equal"])
    if not report["bitwise_equal"]:
        task_default = 12 if "Path" in json.loads(metadata_path(model_path).read_text()).get(
            "task", "") else 24
        table, rows = evaluation_rows({label: other_model, "this model": model_path},
                                      task_default if n_random is None else n_random)
        report["evaluation"] = rows
        report["table"] = table
    return report


def describe(report: dict[str, Any]) -> str:
    other = "shipped" if "shipped" in report else "other"
    lines = [f"{report['model']} against {'the shipped ' if other == 'shipped' else ''}"
             f"{report[other]}" + (f" ({report['env_id']})" if report.get("env_id") else "")
             + ":"]
    for part, name in (("weights", "network weights"), ("statistics", "normalisation statistics")):
        d = report[part]
        lines.append(f"  {name}: bitwise equal" if d["bitwise_equal"] else
                     f"  {name}: differ ({d['arrays_differing']} of {d['arrays']} arrays, "
                     f"largest difference {d['largest_difference']:.3g})")
    if report["bitwise_equal"]:
        lines.append("  the two policies are bitwise the same: every figure of one is the other's")
    else:
        lines += ["  not bitwise the same policy; their evaluations:", "", report["table"]]
    return "\n".join(lines)


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("model", type=Path, help="an SB3 model.zip (train_ppo.py's, best/'s "
                        "or a checkpoint's), with its statistics and JSON beside it")
    parser.add_argument("--against", type=Path, default=None,
                        help="another model (default: the one shipped for the model's env)")
    parser.add_argument("--episodes", type=int, default=None,
                        help="random episodes of the evaluation set (default: evaluate.py's)")
    parser.add_argument("--out", type=Path, default=None, help="write compare.json/.md here")
    args = parser.parse_args(argv)
    for path in filter(None, (args.model, args.against)):
        if not path.is_file():
            parser.error(f"{path} is not a file")
    if args.episodes is not None and args.episodes < 1:
        parser.error(f"--episodes must be >= 1, got {args.episodes}")
    return args


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    report = compare(args.model, args.against, args.episodes)
    text = describe(report)
    print(text)
    if args.out is not None:
        write_atomically(args.out / "compare.json", json.dumps(report, indent=2) + "\n")
        write_atomically(args.out / "compare.md", text + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
