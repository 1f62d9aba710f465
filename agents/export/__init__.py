"""Export the model and the controllers for deployment: C99 headers, ONNX, an example.

``export(out, hub_force, policy, stats)`` writes into directory ``out``:

- ``diffdrive_model.h`` (:func:`diffdrive_gym.export.model_header.model_header`),
- ``diffdrive_controllers.h`` (:func:`agents.export.controllers_header.controllers_header`),
- ``ppo_policy.onnx`` (:func:`agents.export.onnx_policy.policy_onnx`),
- ``example.c`` (:func:`agents.export.example.example_source`).

Everything is generated and written into a temporary directory beside ``out`` first and
only then moved in, so an error leaves nothing half-written in ``out``.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path

FILES: tuple[str, ...] = ("diffdrive_model.h", "diffdrive_controllers.h", "ppo_policy.onnx",
                          "example.c")
"""What :func:`export` writes, in this order."""


def export(
    out: str | os.PathLike,
    hub_force: str = "wheel",
    policy: str | os.PathLike | None = None,
    stats: str | os.PathLike | None = None,
) -> list[Path]:
    """Write the deployment files into directory ``out`` (created if missing).

    hub_force: "wheel" or "post", the model's and the LQR design's force law; policy: an
    SB3 PPO ``model.zip`` (default: the shipped policy); stats: its VecNormalize pickle
    (default: beside it, ``agents.export.policy_weights.default_stats_path``). Returns the paths
    written. ValueError (naming the option) for an unknown law, a missing or non-PPO
    policy, or an ``out`` that exists and is not a directory.
    """
    from agents.export.controllers_header import controllers_header
    from agents.export.example import example_source
    from agents.export.onnx_policy import policy_onnx
    from agents.export.policy_weights import load_policy_weights
    from diffdrive_gym.export.model_header import model_header
    from diffdrive_gym.simulation.layout import HUB_FORCE_LAWS

    if hub_force not in HUB_FORCE_LAWS:
        raise ValueError(f"--hub-force must be one of {list(HUB_FORCE_LAWS)}, got {hub_force!r}")
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out {str(out)!r} exists and is not a directory")
    if policy is None:
        from agents.ppo import SHIPPED_ENV_ID, shipped_policy_files

        policy, default_stats = shipped_policy_files(SHIPPED_ENV_ID)
        stats = stats if stats is not None else default_stats
    try:
        weights = load_policy_weights(policy, stats)
    except ValueError as error:
        raise ValueError(f"--policy: {error}") from None
    if weights.n_env_obs != 12:
        raise ValueError(f"--policy: the policy takes {weights.n_env_obs} observations "
                         f"(besides {2 * weights.command_history} command-history and "
                         f"{weights.n_base} LQR inputs); the line task (example.c, the C "
                         "encoder) has 12")
    texts = {
        "diffdrive_model.h": model_header(hub_force),
        "diffdrive_controllers.h": controllers_header(weights, hub_force),
        "example.c": example_source(hub_force),
    }
    model = policy_onnx(weights)

    out.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(dir=out.parent, prefix=f".{out.name}.export-"))
    try:
        for name, text in texts.items():
            (staging / name).write_text(text)
        (staging / "ppo_policy.onnx").write_bytes(model.SerializeToString())
        if not out.exists():
            os.replace(staging, out)
        else:
            for name in FILES:
                os.replace(staging / name, out / name)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    return [out / name for name in FILES]
