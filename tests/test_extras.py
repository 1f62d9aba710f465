"""A missing optional dependency names the extra that installs it.

Each check runs in a fresh interpreter where the module is hidden the way Python itself
treats a module it must not import (``sys.modules[name] = None``: ``import`` raises
ModuleNotFoundError with that name), as on an install without the extra.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


def run_without(modules: list[str], code: str) -> subprocess.CompletedProcess:
    hide = "".join(f"sys.modules[{name!r}] = None\n" for name in modules)
    return subprocess.run([sys.executable, "-c", f"import sys\n{hide}{code}"], cwd=REPO,
                          capture_output=True, text=True, timeout=120)


@pytest.mark.parametrize("construct", ["make_agent('ppo')", "PPOAgent()"])
def test_the_ppo_agent_without_the_train_extra_names_it(construct: str) -> None:
    done = run_without(["stable_baselines3", "torch"], f"""
from agents import make_agent, MissingExtraError
from agents.ppo import PPOAgent
try:
    {construct}
except MissingExtraError as error:
    assert isinstance(error, ModuleNotFoundError) and error.name == "stable_baselines3"
    print(error)
""")
    assert done.returncode == 0, done.stderr[-2000:]
    assert 'pip install "diffdrive-gym[train]"' in done.stdout
    assert "the 'ppo' agent needs stable_baselines3" in done.stdout


def test_the_classical_agents_need_no_extra() -> None:
    done = run_without(["stable_baselines3", "torch", "ray"], """
from agents import AGENT_NAMES, make_agent
print([type(make_agent(name)).__name__ for name in AGENT_NAMES if name != "ppo"])
""")
    assert done.returncode == 0, done.stderr[-2000:]
    assert "LQRAgent" in done.stdout


def test_a_program_without_its_extra_exits_naming_it() -> None:
    done = run_without(["stable_baselines3"], """
from diffdrive_zoo.__main__ import main
sys.exit(main(["train-ppo", "--timesteps", "8"]))
""")
    assert done.returncode == 1
    assert 'diffdrive-zoo train-ppo needs stable_baselines3' in done.stderr
    assert 'pip install "diffdrive-gym[train]"' in done.stderr
    assert "Traceback" not in done.stderr


def test_another_missing_module_is_not_blamed_on_an_extra() -> None:
    done = run_without(["scipy"], """
from agents import extra_needed_by
try:
    with extra_needed_by("this"):
        import scipy
except ModuleNotFoundError as error:
    print(type(error).__name__)
""")
    assert done.stdout.strip() == "ModuleNotFoundError", done.stderr[-2000:]
