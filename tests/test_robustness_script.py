"""scripts/robustness.py: its columns compute what they say, and the script runs end to end."""

from __future__ import annotations

import json

import numpy as np
import pytest

from diffdrive_zoo import robustness
from tests.test_scripts_post import PNG_MAGIC


def test_episode_metrics_on_a_known_episode() -> None:
    """200 steps: 1 cm for the first half, then a 2 mm offset with a +-1 mm weave;
    actions alternating by 0.1 in the second half."""
    n = 200
    t = np.arange(n)
    e = np.where(t < 100, 0.01, 0.002 + 0.001 * np.cos(np.pi * t))
    a = np.full((n, 2), 0.5)
    a[100:, 0] += 0.05 * (-1.0) ** t[100:]
    metrics = robustness.episode_metrics(
        {"e": e, "progress": np.linspace(0.1, 20.0, n), "a": a, "terminated": False})
    assert metrics["mean_abs_cte_m"] == pytest.approx(0.5 * 0.01 + 0.5 * 0.002, abs=1e-15)
    assert metrics["ss_rms_cte_m"] == pytest.approx(np.sqrt(0.002**2 + 0.001**2), rel=1e-12)
    assert metrics["weave_m"] == pytest.approx(0.002, rel=1e-12)
    assert metrics["roughness"] == pytest.approx(0.1 / 2, rel=1e-12)  # one motor of two
    assert metrics["distance_m"] == 20.0 and metrics["terminated"] == 0.0
    assert metrics["effort"] == pytest.approx(np.mean(0.5 * np.sum(a**2, axis=1)))


def test_the_script_writes_its_table_json_and_plots(tmp_path) -> None:
    """LQR and the shipped PPO on the post's case in every condition (--episodes 0)."""
    assert robustness.main(["--agents", "lqr", "ppo", "--episodes", "0",
                            "--out", str(tmp_path)]) == 0
    summary = json.loads((tmp_path / "robustness.json").read_text())
    assert list(summary) == list(robustness.CONDITIONS)
    table = (tmp_path / "robustness.md").read_text().splitlines()
    assert len(table) == 2 + 2 * len(robustness.CONDITIONS)
    assert "weave, last 2 s (cm p-p)" in table[0]
    for condition, rows in summary.items():
        for name, row in rows.items():
            assert row["terminations"] == 0, (condition, name)
            assert row["distance_fraction"] > 0.95, (condition, name)
    nominal = summary["nominal"]
    assert nominal["ppo"]["roughness"] <= 0.01 and nominal["ppo"]["ss_rms_cte_m"] <= 0.001
    assert nominal["lqr"]["weave_m"] < 1e-6  # the LQR settles in the post's case
    for name in ("steady_actions.png", "latency.png"):
        assert (tmp_path / name).read_bytes()[:8] == PNG_MAGIC


def test_evaluate_py_task_robustness_runs_the_same_table(tmp_path) -> None:
    """``scripts/evaluate.py --task robustness`` (the issue's entry point) delegates to
    robustness.py; agents it cannot run are refused with the allowed ones named."""
    import subprocess
    import sys

    from tests.test_scripts_post import REPO_ROOT

    done = subprocess.run([sys.executable, "scripts/evaluate.py", "--task", "robustness",
                           "--agents", "pid", "--episodes", "0", "--out", str(tmp_path)],
                          cwd=REPO_ROOT, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    rows = (tmp_path / "robustness.md").read_text().splitlines()[2:]
    assert [row.split(" | ")[1] for row in rows] == ["pid"] * len(robustness.CONDITIONS)
    refused = subprocess.run([sys.executable, "scripts/evaluate.py", "--task", "robustness",
                              "--agents", "rllib"], cwd=REPO_ROOT, capture_output=True,
                             text=True, timeout=300)
    assert refused.returncode == 2 and "--task robustness runs the agents" in refused.stderr
