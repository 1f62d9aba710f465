"""The results page's data: written by ``diffdrive-zoo results``, stamped, committed.

``produce`` runs a real program (the post's figures, a few seconds) and stamps it; a run
that fails leaves the previous result untouched; and every result the page includes is
committed with a stamp whose revision is in this repository's history.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
from pathlib import Path

import pytest

from diffdrive_zoo import PROGRAMS, results

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "docs" / "results" / "data"


def test_produce_runs_the_program_and_stamps_its_output(tmp_path):
    target = results.produce("post", tmp_path)
    assert target == tmp_path / "post"
    assert {"drift_k2_0.99.png", "circle.png", "stdout.txt", "stamp.json", "stamp.md"} <= {
        p.name for p in target.iterdir()}
    assert "lateral drift at 10 s, K2 = 0.99, hub_force=post: -2.44" in (
        target / "stdout.txt").read_text()
    stamp = json.loads((target / "stamp.json").read_text())
    assert stamp["command"] == "diffdrive-zoo reproduce-post --out DIR"
    head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True,
                          text=True, check=True).stdout.strip()
    assert stamp["revision"]["commit"] == head
    assert stamp["machine"]["cores"] == os.cpu_count()
    assert stamp["machine"]["cpu"] and stamp["wall_time_s"] > 0
    assert stamp["versions"]["diffdrive-gym"]
    assert stamp["command"] in (target / "stamp.md").read_text()
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no staging left


def test_a_failed_run_leaves_the_previous_result(tmp_path):
    previous = tmp_path / "line"
    previous.mkdir()
    (previous / "results.md").write_text("the previous table\n")
    with pytest.raises(ValueError, match="model_path"):
        results.produce("line", tmp_path, ppo_model=str(tmp_path / "missing.zip"))
    assert (previous / "results.md").read_text() == "the previous table\n"
    assert [p.name for p in tmp_path.iterdir()] == ["line"]


def test_unknown_results_are_refused(tmp_path):
    with pytest.raises(ValueError, match="unknown result 'speed'"):
        results.produce("speed", tmp_path)
    assert set(p for p, _ in results.RESULTS.values()) <= set(PROGRAMS)


def test_the_page_includes_every_committed_result_with_its_stamp():
    page = (ROOT / "docs" / "results" / "index.md").read_text()
    for name in results.RESULTS:
        stamp = json.loads((DATA / name / "stamp.json").read_text())
        assert f"data/{name}/stamp.md" in page
        commit = stamp["revision"]["commit"]
        assert re.fullmatch(r"[0-9a-f]{40}", commit)
        ancestor = subprocess.run(["git", "merge-base", "--is-ancestor", commit, "HEAD"],
                                  cwd=ROOT, capture_output=True)
        assert ancestor.returncode == 0, f"{name}: {commit} is not in this history"
        for included in re.findall(rf"data/{name}/([\w.]+)", page):
            assert (DATA / name / included).is_file(), f"{name}/{included} is missing"
