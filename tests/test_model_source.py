"""The model's derived kernel source: shipped with the package, read instead of derived.

The shipped copies (``diffdrive_gym/simulation/derived/``) must be what a fresh derivation
gives now; a stale copy (the model, the layout or the generator changed) is never read,
because its name carries the hash of those inputs, and this test then fails until
``python scripts/derive_model.py`` writes the new ones.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from diffdrive_gym import cache
from diffdrive_gym.simulation import model_source
from diffdrive_gym.simulation.layout import HUB_FORCE_LAWS

REPO_ROOT = Path(__file__).resolve().parent.parent


@pytest.mark.parametrize("hub_force", HUB_FORCE_LAWS)
def test_the_shipped_source_is_a_fresh_derivation(hub_force: str) -> None:
    path = model_source.SHIPPED_DIR / model_source._file_name(hub_force)
    assert path.is_file(), f"no shipped source for {hub_force!r}: run scripts/derive_model.py"
    shipped = model_source._parse(cache.read_checksummed(path))
    assert shipped == model_source.kernel_source(hub_force), \
        "the shipped source is stale: run scripts/derive_model.py"
    others = sorted(model_source.SHIPPED_DIR.glob(f"model_{hub_force}_*.txt"))
    assert others == [path], "stale copies under other keys are removed by ship()"


def test_a_cold_cache_builds_the_env_without_sympy(tmp_path: Path) -> None:
    """Empty kernel cache: the env is made, reset and stepped from the shipped source,
    and the cache then holds the source and the kernel modules."""
    code = ("import json, sys, gymnasium as gym, diffdrive_gym\n"
            "env = gym.make('DiffDriveLine-v1'); env.reset(seed=0)\n"
            "env.step(env.action_space.sample())\n"
            "print(json.dumps({'sympy': 'sympy' in sys.modules}))\n")
    env = {**os.environ, cache.CACHE_ENV_VAR: str(tmp_path)}
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(REPO_ROOT), env.get("PYTHONPATH")]))
    done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                          text=True, timeout=600, check=True)
    assert json.loads(done.stdout.strip().splitlines()[-1]) == {"sympy": False}
    assert len(list(tmp_path.glob("kernels_wheel_*.py"))) == 2  # the core's and the task's


def test_the_key_names_every_input(monkeypatch) -> None:
    """Another sympy or another law gives another key (so another file)."""
    key = model_source.model_key("wheel")
    assert model_source.model_key("post") != key
    monkeypatch.setattr(cache, "distribution_version", lambda name: "0.0-other")
    assert model_source.model_key("wheel") != key


def test_a_damaged_cached_copy_is_derived_again(tmp_path: Path, monkeypatch) -> None:
    """A cached copy that fails its checksum is neither used nor trusted: with no shipped
    copy to fall back on, the source is derived afresh and the cache repaired."""
    monkeypatch.setenv(cache.CACHE_ENV_VAR, str(tmp_path))
    monkeypatch.setattr(model_source, "SHIPPED_DIR", tmp_path / "nothing shipped")
    monkeypatch.setattr(model_source, "_memory", {})
    name = model_source._file_name("wheel")
    (tmp_path / name).write_bytes(b"# diffdrive-gym cache, sha256=0\n# N_CONSTANTS = 1\nx\n")
    source = model_source.model_source("wheel")
    assert source == model_source.kernel_source("wheel")
    assert model_source._parse(cache.read_checksummed(tmp_path / name)) == source
