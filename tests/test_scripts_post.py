"""The post-reproduction scripts: reproduce_post.py runs, post_method ports the post faithfully.

``scripts/post_method.py`` is the post's own method (LagrangesMethod with multipliers,
d = 0, lambdify, odeint) and the baseline of ``scripts/benchmark.py``; agreeing with
``simulate(..., hub_force="post")`` checks the port against our model and vice versa.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path
from types import ModuleType

import numpy as np
import pytest

from diffdrive_gym import RobotParams, simulate

REPO_ROOT = Path(__file__).resolve().parent.parent
SCRIPTS = REPO_ROOT / "scripts"
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
POST_DRIFT = -2.4425  # m, y(10 s), post law, K2 = 0.99, 24/24 V (both methods agree)


def load_benchmark() -> ModuleType:
    """scripts/benchmark.py as a module (the repo's benchmark is not part of the package)."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("benchmark_script", SCRIPTS / "benchmark.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def post_method() -> ModuleType:
    from diffdrive_zoo import post_method

    return post_method


@pytest.fixture(scope="module")
def post_rhs(post_method):
    """The post's lambdified rhs, built once (a few seconds of sympy)."""
    return post_method.build()


def test_reproduce_post_writes_plots_and_prints_the_drift(tmp_path: Path) -> None:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(REPO_ROOT), env.get("PYTHONPATH")) if p)
    done = subprocess.run(
        [sys.executable, str(SCRIPTS / "reproduce_post.py"), "--out", str(tmp_path)],
        capture_output=True, text=True, env=env, timeout=120,
    )
    assert done.returncode == 0, done.stderr
    pngs = sorted(p.name for p in tmp_path.glob("*.png"))
    assert pngs == ["circle.png", "drift.png", "drift_k2_0.99.png", "straight.png"]
    for name in pngs:
        data = (tmp_path / name).read_bytes()
        assert data.startswith(PNG_MAGIC) and len(data) > 10_000, name
    drifts = dict(re.findall(r"K2 = 0\.99, hub_force=(\w+): ([-+]\d+\.\d+) m", done.stdout))
    assert set(drifts) == {"post", "wheel"}, done.stdout
    assert float(drifts["post"]) == pytest.approx(POST_DRIFT, abs=5e-4)  # the post's "2.5 m"
    assert float(drifts["wheel"]) < float(drifts["post"])  # tau/r: faster, drifts further
    table = [line.split() for line in done.stdout.splitlines()
             if line.split()[:1] in (["circle"], ["straight"], ["drift"])]
    assert len(table) == 6  # 3 experiments x 2 laws
    straight = [row for row in table if row[0] == "straight"]
    assert all(abs(float(row[3])) < 1e-9 + 5e-5 for row in straight)  # y printed to 4 dp


def test_reproduce_post_table_without_plots(tmp_path: Path) -> None:
    from diffdrive_zoo import reproduce_post as reproduce

    rows = reproduce.summary_rows(reproduce.run_all())
    by_case = {(row["experiment"], row["law"]): row for row in rows}
    assert len(by_case) == 6
    assert by_case[("drift", "post")]["drift_10s"] == pytest.approx(POST_DRIFT, abs=5e-4)
    for law in ("post", "wheel"):
        assert abs(by_case[("straight", law)]["y"]) < 1e-9
        assert -180.0 < by_case[("circle", law)]["heading_deg"] <= 180.0
    assert reproduce.main(["--no-plots", "--out", str(tmp_path / "unused")]) == 0
    assert not (tmp_path / "unused").exists()


def test_post_method_reproduces_the_drift(post_method, post_rhs) -> None:
    xs = post_method.run(post_method.POST_VALUES_K2_099, (24.0, 24.0), 10.0, 1000,
                         rhs_func=post_rhs)
    assert xs.shape == (1000, len(post_method.POST_STATE_NAMES)) == (1000, 15)
    y_post = xs[-1, post_method.POST_STATE_NAMES.index("y")]
    ours = simulate((24.0, 24.0), 10.0, params=RobotParams(K2=0.99), hub_force="post")
    assert y_post == pytest.approx(ours["y"][-1], rel=0.01)
    assert y_post == pytest.approx(POST_DRIFT, abs=5e-3)


@pytest.mark.parametrize(
    ("voltages", "t_final", "n_samples", "params"),
    [((24.0, 20.0), 30.0, 3000, RobotParams()),  # the post's circle
     ((20.0, 20.0), 10.0, 1000, RobotParams())],  # the post's straight line
)
def test_post_method_matches_simulate(post_method, post_rhs, voltages, t_final, n_samples,
                                      params) -> None:
    xs = post_method.run(post_method.values_from_params(params), voltages, t_final, n_samples,
                         rhs_func=post_rhs)
    ours = simulate(voltages, t_final, params=params, hub_force="post")
    names = post_method.POST_STATE_NAMES
    for name in ("x", "y", "theta", "phi1_dot", "i1"):
        expected = np.interp(np.linspace(0, t_final, n_samples), ours.t, ours[name])
        scale = max(1.0, float(np.max(np.abs(expected))))
        assert np.max(np.abs(xs[:, names.index(name)] - expected)) < 0.01 * scale, name


def test_post_method_rejects_bad_input(post_method) -> None:
    values = post_method.POST_VALUES
    with pytest.raises(ValueError, match="values"):
        post_method.run(values[:-1], (24.0, 24.0), 10.0, 100)
    with pytest.raises(ValueError, match="t_final"):
        post_method.run(values, (24.0, 24.0), 0.0, 100)
    with pytest.raises(ValueError, match="n_samples"):
        post_method.run(values, (24.0, 24.0), 10.0, 1)
    with pytest.raises(ValueError, match="voltages"):
        post_method.run(values, (24.0, 24.0, 1.0), 10.0, 100)
    with pytest.raises(ValueError, match="d"):
        post_method.values_from_params(RobotParams(d=0.1))


def test_benchmark_sections_are_registered_and_selectable() -> None:
    benchmark = load_benchmark()
    assert list(benchmark.SECTIONS)[:3] == ["drift", "batch", "startup"]
    picked = benchmark.selected_sections(["startup,drift"])
    assert [s.name for s in picked] == ["drift", "startup"]
    with pytest.raises(ValueError, match="unknown section"):
        benchmark.selected_sections(["nope"])
    report = benchmark.Report()
    report.begin("demo", "demo")
    assert report.ratio("r", 3.0, 2.0, baseline="b", target=1.0) == 1.5
    assert report.sections["demo"]["r"]["target_met"] is True
