"""The wheel stands alone: built from the tracked files, installed with its train and export
extras into a fresh virtual environment (no system site-packages, no repository on the
path), and used from a directory outside the repository with an empty kernel cache.

Minutes, most of them pip installing torch and stable-baselines3 from its cache, so the
test is marked ``wheel``: the main suite deselects it (pyproject's addopts) and
``.ci/run`` runs it on its own (``python -m pytest -q -m wheel``).
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import pytest

pytestmark = pytest.mark.wheel

REPO = Path(__file__).resolve().parents[1]
TORCH = "torch==2.13.0"  # the CPU build; first, so no extra pulls a CUDA one
PACKAGE_DATA = ["diffdrive_zoo/hyperparams/ppo.yml", "diffdrive_gym/integrations/rllib_ppo.yml",
                "agents/policies/ppo_diffdrive.zip", "agents/policies/ppo_line_v1.zip",
                "agents/policies/ppo_path.zip", "agents/policies/ppo_line_v1.json",
                "agents/policies/ppo_line_v1_vecnormalize.pkl"]
CHECK = """
import json, sys
from pathlib import Path
import gymnasium as gym, numpy as np
import agents, diffdrive_gym, diffdrive_zoo
from agents import AGENT_NAMES, make_agent
from diffdrive_gym.integrations import rllib
from diffdrive_zoo.train_ppo import DEFAULT_CONFIG, load_hyperparams

from diffdrive_gym.registration import ENVS
ids = sorted(ENVS)
for env_id in ids:
    env = gym.make(env_id)
    obs, _ = env.reset(seed=0)
    obs, *_ = env.step(env.action_space.sample())
    assert np.all(np.isfinite(obs["observation"] if isinstance(obs, dict) else obs)), env_id
    vector = gym.make_vec(env_id, num_envs=2, vectorization_mode="vector_entry_point")
    vector.reset(seed=0)
    vector.step(vector.action_space.sample())
line = gym.make("DiffDriveLine-v1")
obs, _ = line.reset(seed=0)
actions = {}
for name in AGENT_NAMES:
    agent = make_agent(name, env=line)
    agent.reset()
    actions[name] = agent.act(obs).tolist()
assert rllib.load_hyperparams(), "rllib_ppo.yml is package data"
assert load_hyperparams(DEFAULT_CONFIG)["policy"] == "MlpPolicy"
print(json.dumps({"ids": ids, "agents": actions,
                  "files": [m.__file__ for m in (agents, diffdrive_gym, diffdrive_zoo)]}))
"""


def tracked_copy(destination: Path) -> Path:
    """The repository's tracked files (no build/, .venv or caches that could leak into
    the wheel), copied to ``destination``."""
    listed = subprocess.run(["git", "ls-files", "-z"], cwd=REPO, capture_output=True,
                            check=True).stdout.decode().split("\0")
    for name in filter(None, listed):
        if (REPO / name).is_file():
            (destination / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(REPO / name, destination / name)
    return destination


def run(command: list[str], cwd: Path, env: dict[str, str], timeout: float = 900
        ) -> subprocess.CompletedProcess:
    done = subprocess.run(command, cwd=cwd, env=env, capture_output=True, text=True,
                          timeout=timeout)
    assert done.returncode == 0, f"{command}:\n{done.stdout[-2000:]}\n{done.stderr[-4000:]}"
    return done


@pytest.fixture(scope="module")
def installed(tmp_path_factory: pytest.TempPathFactory) -> dict:
    """Build the wheel, make a venv with this interpreter, install torch then the wheel
    with ``[train,export]``; the venv, an environment for it and the timings."""
    root = tmp_path_factory.mktemp("wheel")
    timings = {}
    start = time.perf_counter()
    source = tracked_copy(root / "source")
    run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "--quiet",
         "--wheel-dir", str(root / "dist"), str(source)], cwd=root, env=dict(os.environ))
    (wheel,) = (root / "dist").glob("diffdrive_gym-*.whl")
    timings["build_s"] = time.perf_counter() - start
    start = time.perf_counter()
    venv = root / "venv"
    run([sys.executable, "-m", "venv", str(venv)], cwd=root, env=dict(os.environ))
    env = {key: value for key, value in os.environ.items()
           if key not in ("PYTHONPATH", "VIRTUAL_ENV", "PYTHONHOME")}
    env.update({"PATH": f"{venv / 'bin'}{os.pathsep}{env.get('PATH', '')}",
                "DIFFDRIVE_GYM_CACHE_DIR": str(root / "kernel_cache"), "MPLBACKEND": "Agg",
                "OMP_NUM_THREADS": "1", "PIP_DISABLE_PIP_VERSION_CHECK": "1"})
    python = str(venv / "bin" / "python")
    run([python, "-m", "pip", "install", "--quiet", TORCH], cwd=root, env=env)
    run([python, "-m", "pip", "install", "--quiet", f"{wheel}[train,export]"], cwd=root,
        env=env)
    timings["install_s"] = time.perf_counter() - start
    elsewhere = root / "elsewhere"
    elsewhere.mkdir()
    print(f"wheel test: built in {timings['build_s']:.0f} s, venv and installs "
          f"{timings['install_s']:.0f} s")
    return {"wheel": wheel, "venv": venv, "python": python, "env": env, "cwd": elsewhere,
            "timings": timings}


def test_the_wheel_holds_the_package_data(installed) -> None:
    with zipfile.ZipFile(installed["wheel"]) as archive:
        names = set(archive.namelist())
    missing = [name for name in PACKAGE_DATA if name not in names]
    assert not missing, f"not in the wheel: {missing}"
    assert not [name for name in names if name.startswith(("tests/", "scripts/", "build/"))]


def test_every_id_and_agent_works_from_the_installed_package(installed) -> None:
    done = run([installed["python"], "-c", CHECK], cwd=installed["cwd"], env=installed["env"])
    report = json.loads(done.stdout.strip().splitlines()[-1])
    for path in report["files"]:
        assert Path(path).resolve().is_relative_to(installed["venv"].resolve()), path
    assert {"DiffDriveLine-v0", "DiffDriveLine-v1", "DiffDrivePath-v0"} <= set(report["ids"])
    from agents import AGENT_NAMES

    assert set(report["agents"]) == set(AGENT_NAMES)


def test_the_programs_run_from_the_installed_package(installed) -> None:
    """Training (and resuming), evaluation, the comparison, the robustness table, export
    and the post's table, each by its console-script name (the post's also as ``python -m
    diffdrive_zoo``), from a directory outside the repository; the Ray programs need the
    rllib venv (tests_rllib)."""
    cwd, env = installed["cwd"], installed["env"]
    zoo = str(installed["venv"] / "bin" / "diffdrive-zoo")
    short = ["--n-envs", "4", "--eval-every", "512", "--eval-episodes", "1",
             "--checkpoint-every", "512", "--no-progress-bar"]
    run([zoo, "train-ppo", "--timesteps", "1024", "--out", "run", *short], cwd, env)
    run([zoo, "train-ppo", "--resume", "run", "--timesteps", "2048", "--no-progress-bar"],
        cwd, env)
    summary = json.loads((cwd / "run" / "train_summary.json").read_text())
    assert summary["timesteps"] == 2048 and summary["resumed_from"] == 1024
    assert Path(summary["config"]).resolve().is_relative_to(installed["venv"].resolve())
    done = run([zoo, "evaluate", "--agents", "pid", "ppo", "--ppo-model", "run/model.zip",
                "--episodes", "1", "--no-plots"], cwd, env)
    assert "| ppo |" in done.stdout and (cwd / "outputs" / "eval" / "results.json").is_file()
    done = run([zoo, "compare", "run/model.zip", "--episodes", "1"], cwd, env)
    assert "| shipped |" in done.stdout
    run([zoo, "robustness", "--agents", "lqr", "--episodes", "1", "--out", "robustness"],
        cwd, env)
    assert (cwd / "robustness" / "robustness.json").is_file()
    run([zoo, "export", "--out", "exported"], cwd, env)
    for name in ("diffdrive_model.h", "diffdrive_controllers.h", "ppo_policy.onnx"):
        assert (cwd / "exported" / name).stat().st_size > 0, name
    done = run([installed["python"], "-m", "diffdrive_zoo", "reproduce-post", "--no-plots"],
               cwd, env)
    assert "hub_force=post: -2.4425 m" in done.stdout  # the post's drift
    assert not (cwd / "diffdrive_zoo").exists() and not (cwd / "agents").exists()
