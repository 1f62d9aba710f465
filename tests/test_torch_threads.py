"""Torch's threads by phase of PPO (``TorchThreadsCallback``, ``train_ppo --threads`` and
``--update-threads``): the rollouts in one count, the gradient updates in another, in a
real SB3 PPO run; the counts are kept by a resumed run and checked."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback

from diffdrive_gym.integrations.sb3 import DiffDriveVecEnv
from diffdrive_zoo import train_ppo
from diffdrive_zoo.callbacks import TorchThreadsCallback


class ThreadsDuringSteps(BaseCallback):
    """Torch's thread count at every env step of the rollouts."""

    def __init__(self) -> None:
        super().__init__(verbose=0)
        self.seen: set[int] = set()

    def _on_step(self) -> bool:
        self.seen.add(torch.get_num_threads())
        return True


def test_rollouts_and_updates_run_in_their_own_thread_counts() -> None:
    before = torch.get_num_threads()
    try:
        torch.set_num_threads(1)
        model = PPO("MlpPolicy", DiffDriveVecEnv(4, env_id="DiffDriveLine-v0"), n_steps=16,
                    batch_size=32, n_epochs=1, seed=0, device="cpu")
        in_updates: set[int] = set()
        update = model.train

        def train() -> None:
            in_updates.add(torch.get_num_threads())
            update()

        model.train = train
        steps = ThreadsDuringSteps()
        model.learn(3 * 64, callback=[TorchThreadsCallback(rollout=1, update=2), steps])
        assert steps.seen == {1} and in_updates == {2}
        assert torch.get_num_threads() == 1  # the rollout count again after training
    finally:
        torch.set_num_threads(before)


@pytest.mark.parametrize("value", [0, -1, 1.5, True])
def test_thread_counts_must_be_positive_integers(value: object) -> None:
    with pytest.raises(ValueError, match="update threads must be an integer >= 1"):
        TorchThreadsCallback(rollout=1, update=value)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="rollout threads must be an integer >= 1"):
        TorchThreadsCallback(rollout=value, update=1)  # type: ignore[arg-type]


def test_the_update_threads_are_a_setting_of_the_run(tmp_path: Path) -> None:
    args = train_ppo.parse_args(["--out", str(tmp_path), "--update-threads", "1"])
    settings = train_ppo.run_settings(args)
    assert settings["threads"] == 1 and settings["update_threads"] == 1
    default = train_ppo.run_settings(train_ppo.parse_args(["--out", str(tmp_path)]))
    assert default["update_threads"] == train_ppo.default_update_threads()
    assert 1 <= train_ppo.default_update_threads() <= 2


def test_a_resumed_run_keeps_its_update_threads(tmp_path: Path) -> None:
    """A run from before the split resumes with its one count for both phases."""
    settings = train_ppo.run_settings(train_ppo.parse_args(["--out", str(tmp_path)]))
    written = {**settings, "update_threads": 2}
    (tmp_path / train_ppo.SETTINGS_FILE).write_text(json.dumps(written))
    resumed = train_ppo.run_settings(train_ppo.parse_args(["--resume", str(tmp_path)]))
    assert resumed["update_threads"] == 2
    given = train_ppo.parse_args(["--resume", str(tmp_path), "--update-threads", "1"])
    assert train_ppo.run_settings(given)["update_threads"] == 1
    older = {key: value for key, value in settings.items() if key != "update_threads"}
    (tmp_path / train_ppo.SETTINGS_FILE).write_text(json.dumps({**older, "threads": 1}))
    resumed = train_ppo.run_settings(train_ppo.parse_args(["--resume", str(tmp_path)]))
    assert resumed["update_threads"] == 1


def test_update_threads_below_one_are_refused(capsys: pytest.CaptureFixture) -> None:
    with pytest.raises(SystemExit) as exit_:
        train_ppo.parse_args(["--update-threads", "0"])
    assert exit_.value.code == 2
    assert "--update-threads must be >= 1, got 0" in capsys.readouterr().err
