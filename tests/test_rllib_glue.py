"""The Ray-free parts of the RLlib glue, in the main venv (which has no ray).

The training itself is tested in ``tests_rllib`` (``nox -s rllib``, its own venv).
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

import agents
from agents import AGENT_NAMES, OPTIONAL_AGENTS, agent_class
from diffdrive_gym.integrations import rllib as drl

REPO = Path(__file__).resolve().parents[1]


def test_importing_agents_and_the_glue_does_not_import_ray() -> None:
    code = ("import sys, agents, diffdrive_gym.integrations.rllib, agents.base; "
            "assert 'ray' not in sys.modules, 'ray imported'")
    subprocess.run([sys.executable, "-c", code], check=True, cwd=REPO)


def test_rllib_is_an_optional_agent() -> None:
    assert "rllib" in agents.AGENTS and OPTIONAL_AGENTS == ("rllib",)
    assert "rllib" not in AGENT_NAMES  # make_agent(name) alone cannot build it
    with pytest.raises(ValueError, match="rllib"):
        agent_class("nope")


def test_env_config_keys_come_from_the_constructor() -> None:
    keys = drl.env_constructor_keys("DiffDriveLine-v0")
    assert keys == drl.env_constructor_keys("diffdrive_gym:DiffDriveLine-v0")
    assert {"motor_constant_range", "v_ref", "params"} <= set(keys)
    assert drl.validate_env_config("DiffDriveLine-v0", {"v_ref": 1.5}) == {"v_ref": 1.5}
    with pytest.raises(ValueError, match=r"unknown key\(s\) \['vref'\]; allowed"):
        drl.validate_env_config("DiffDriveLine-v0", {"vref": 1.5})


def test_env_routes_and_ids() -> None:
    assert drl.env_for_route("DiffDriveLine-v0", "module") == "diffdrive_gym:DiffDriveLine-v0"
    assert drl.env_for_route("DiffDriveLine-v0", "setup_hook") == "DiffDriveLine-v0"
    with pytest.raises(ValueError, match="env route"):
        drl.env_for_route("DiffDriveLine-v0", "teleport")
    assert drl.load_hyperparams()["model"]["fcnet_hiddens"] == [64, 64]


def test_evaluate_needs_a_checkpoint_for_the_rllib_agent(tmp_path: Path) -> None:
    done = subprocess.run([sys.executable, "scripts/evaluate.py", "--agents", "rllib",
                           "--out", str(tmp_path)], cwd=REPO, capture_output=True, text=True)
    assert done.returncode != 0 and "--rllib-checkpoint" in done.stderr


@pytest.mark.parametrize("env_id", ["DiffDriveLine-v1", "DiffDrivePath-v1"])
def test_the_default_tune_sweep_makes_valid_envs(env_id: str) -> None:
    """``tune_rllib.py`` with no axis given sweeps ``default_env_axis``: every value must
    make an env (a weight that pushed the reward's weights past 1 failed every trial)."""
    from diffdrive_zoo.tune_rllib import default_env_axis

    key, values = default_env_axis(env_id)
    for value in values:
        assert drl.check_env_config(env_id, {key: value}) == {key: value}
