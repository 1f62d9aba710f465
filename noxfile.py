"""nox sessions: the Ray/RLlib tests in their own virtual environment.

    nox -s rllib          # create .nox/rllib, install torch (CPU) + .[rllib,dev-light], test
    nox -r -s rllib       # reuse the existing venv (skips the installs)
    nox -s docs           # build the docs site (warnings as errors, tutorials executed)

``ray[rllib]`` pins ``gymnasium==1.2.2`` exactly, while the main environment (.venv)
runs the newest gymnasium; a separate venv keeps that pin from downgrading the main tests.
``tests_rllib`` is outside ``tests`` so the main suite never collects it.

pytest runs with the caller's whole environment (``session.run`` passes it through) plus
``SMALL_MACHINE_ENV``: a fresh ``HOME`` / ``XDG_CACHE_HOME`` / ``DIFFDRIVE_GYM_CACHE_DIR`` /
``RAY_TMPDIR`` set by ``.ci/run`` reach the tests, and so do Ray's ``RAY_AUTH_*`` settings.
"""

from __future__ import annotations

import nox

nox.options.sessions = ["rllib"]
nox.options.reuse_existing_virtualenvs = False

TORCH = "torch==2.13.0"  # CPU build; an unpinned torch pulls a multi-GB CUDA build
SMALL_MACHINE_ENV = {"OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
                     "RAY_USAGE_STATS_ENABLED": "0", "RAY_DEDUP_LOGS": "0",
                     "SDL_VIDEODRIVER": "dummy", "MPLBACKEND": "Agg"}


@nox.session(venv_backend="venv")  # pip: the machine's pip config (indexes, constraints)
def rllib(session: nox.Session) -> None:
    """Install ``.[rllib,dev-light]`` beside a pinned CPU torch and run ``tests_rllib``."""
    session.install("--quiet", "--upgrade", "pip", "setuptools>=77", "wheel")
    session.install("--quiet", TORCH)
    session.install("--quiet", "-e", ".[rllib,dev-light]")
    session.run("python", "-c", "import os, ray, gymnasium, torch; "
                "print('ray', ray.__version__, '| gymnasium', gymnasium.__version__, "
                "'| torch', torch.__version__, '| HOME', os.environ['HOME'])")
    session.run("python", "-m", "pytest", "-q", "--durations=5", "tests_rllib", *session.posargs,
                env=SMALL_MACHINE_ENV, include_outer_env=True)


@nox.session(venv_backend="venv")
def docs(session: nox.Session) -> None:
    """Build the docs site as CI does: warnings are errors, the tutorials execute."""
    session.install("--quiet", "--upgrade", "pip", "setuptools>=77", "wheel")
    session.install("--quiet", TORCH)
    session.install("--quiet", "-e", ".[train,render,export,docs]")
    session.run("python", "-m", "sphinx", "-W", "-b", "html", "docs", "docs/_build/html",
                *session.posargs, env=SMALL_MACHINE_ENV, include_outer_env=True)
