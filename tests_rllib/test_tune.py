"""The Tune grid: every (lr, env value) trial runs, its env value reaches its env, and
the best checkpoint is an agent."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from agents import make_agent
from diffdrive_zoo import tune_rllib


def test_grid_over_lr_and_an_env_key_writes_table_and_best_checkpoint(tmp_path: Path) -> None:
    out = tmp_path / "tune"
    code = tune_rllib.main(["--lr", "3e-4", "1e-3", "--env-key", "motor_constant_range",
                            "--env-values", "[0.8, 0.85]", "[1.1, 1.2]",
                            "--envs-per-runner", "16", "--timesteps", "1000",
                            "--num-cpus", "2", "--out", str(out)])
    assert code == 0
    trials = json.loads((out / "results.json").read_text())["trials"]
    assert len(trials) == 4 and all(t["error"] is None for t in trials)
    assert {(t["lr"], tuple(t["motor_constant_range"])) for t in trials} == {
        (lr, rng) for lr in (3e-4, 1e-3) for rng in ((0.8, 0.85), (1.1, 1.2))}
    for trial in trials:  # each trial's env drew from its own range
        lo, hi = trial["motor_constant_range"]
        seen_lo, seen_hi = trial["motor_constants_seen"]
        assert lo <= seen_lo <= seen_hi <= hi
    assert sum(bool(t.get("best")) for t in trials) == 1
    assert "best" in (out / "results.md").read_text()
    agent = make_agent("rllib", checkpoint=out / "best_checkpoint")
    assert agent.act([0.0] * 12).shape == (2,)


def test_unknown_env_key_fails_before_ray(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    import ray

    monkeypatch.setattr(ray, "init", lambda *a, **k: pytest.fail("Ray started"))
    code = tune_rllib.main(["--env-key", "trak_weight", "--env-values", "0.5",
                            "--out", str(tmp_path)])
    assert code == 2
