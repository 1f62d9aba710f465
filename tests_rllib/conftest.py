"""Fixtures for the RLlib tests (run in the rllib venv: ``nox -s rllib``).

One local Ray with 2 CPUs for the whole session (starting Ray costs seconds), in a short
temporary directory of its own; the multi-node test starts its own two nodes instead.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path

import pytest

for _var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
    os.environ.setdefault(_var, "1")
os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")

REPO = Path(__file__).resolve().parents[1]

ray = pytest.importorskip("ray")


def short_tmpdir(prefix: str) -> str:
    """A temp dir with a short path (Ray's unix sockets must stay under 107 bytes)."""
    return tempfile.mkdtemp(prefix=prefix, dir="/tmp")


@pytest.fixture(scope="session")
def ray_local() -> Iterator[None]:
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
