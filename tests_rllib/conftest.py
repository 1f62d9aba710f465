"""Fixtures for the RLlib tests (run in the rllib venv: ``nox -s rllib``).

One local Ray with 2 CPUs for the whole session (starting Ray costs seconds), in a short
temporary directory of its own; the multi-node test starts its own two nodes instead.

Ray's token authentication (on for every cluster by default from Ray 2.61): every Ray the
tests start locally uses a token of this session's own (``RAY_AUTH_TOKEN_PATH``), so no
test writes ``~/.ray/auth_token`` into the user's HOME (Ray's ``ray.init()`` would) and
none can lean on one a previous run left there.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
from collections.abc import Iterator
from pathlib import Path

import pytest

for _var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
    os.environ.setdefault(_var, "1")
os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")

REPO = Path(__file__).resolve().parents[1]

ray = pytest.importorskip("ray")

RAY = str(Path(sys.executable).with_name("ray"))  # the CLI of this venv's Ray
AUTH_VARS = ("RAY_AUTH_MODE", "RAY_AUTH_TOKEN", "RAY_AUTH_TOKEN_PATH")
"""Ray's token authentication settings; a test cluster sets its own, never inherits them."""


def short_tmpdir(prefix: str) -> str:
    """A temp dir with a short path (Ray's unix sockets must stay under 107 bytes)."""
    return tempfile.mkdtemp(prefix=prefix, dir="/tmp")


def generate_token(home: Path) -> Path:
    """``ray get-auth-token --generate`` with ``HOME=home`` (the README's step on the head
    node); returns the token file it wrote, ``home/.ray/auth_token``."""
    env = {k: v for k, v in os.environ.items() if k not in AUTH_VARS}
    subprocess.run([RAY, "get-auth-token", "--generate"], env={**env, "HOME": str(home)},
                   stdin=subprocess.DEVNULL, capture_output=True, check=True, timeout=60)
    token = home / ".ray" / "auth_token"
    assert token.read_text().strip(), f"ray get-auth-token --generate wrote no {token}"
    return token


@pytest.fixture(scope="session", autouse=True)
def session_token() -> Iterator[Path]:
    """This session's token file, as ``RAY_AUTH_TOKEN_PATH`` for every local Ray."""
    home = Path(short_tmpdir("rtk_"))
    try:
        with pytest.MonkeyPatch.context() as patch:
            patch.delenv("RAY_AUTH_TOKEN", raising=False)
            patch.setenv("RAY_AUTH_TOKEN_PATH", str(generate_token(home)))
            yield Path(os.environ["RAY_AUTH_TOKEN_PATH"])
    finally:
        shutil.rmtree(home, ignore_errors=True)


@pytest.fixture(scope="session")
def ray_local(session_token: Path) -> Iterator[None]:
    """A local Ray: 2 CPUs, thread caps in every worker, its own session directory."""
    from diffdrive_gym.integrations import rllib as drl

    temp_dir = short_tmpdir("rlt_")
    ray.init(num_cpus=2, runtime_env=drl.runtime_env(), include_dashboard=False,
             _temp_dir=temp_dir, log_to_driver=False)
    try:
        yield
    finally:
        ray.shutdown()
        shutil.rmtree(temp_dir, ignore_errors=True)
