"""An RLlib-trained policy (``scripts/train_rllib.py``) as an agent: ``reset()``, ``act(obs)``
(one observation or a batch).

Needs Ray (``pip install -e ".[rllib]"``, its own venv: ``nox -s rllib``); importing
``agents`` does not import this module, and this module imports ray only when an agent
is built. The policy is the checkpoint's RLModule (``default_policy``), run on CPU with
one torch thread; its action is the mean of the Gaussian (deterministic), clipped to
[-1, 1]. Trained with ``normalize_actions=False`` and no observation filter, the module
maps the env's observation to the env's action directly.
"""

from __future__ import annotations

import os
from typing import Any

import numpy as np

from agents.base import Agent


class RLlibAgent(Agent):
    """A PPO policy from an RLlib Algorithm checkpoint (or an RLModule checkpoint).

    Args:
        env: the env it will run in (see :class:`agents.base.Agent`): its observation
            layout is checked; the policy reads no other setting.
        checkpoint: directory written by ``Algorithm.save`` (``train_rllib.py --out DIR``
            writes ``DIR/checkpoint``) or the RLModule directory inside one.
        **settings: settings of the default line env when ``env`` is not given.
    """

    name = "rllib"

    def __init__(self, env: Any = None, *, checkpoint: str | os.PathLike,
                 **settings: Any) -> None:
        super().__init__(env, **settings)
        import torch
        from ray.rllib.core.rl_module.rl_module import RLModule

        from diffdrive_gym.integrations.rllib import module_checkpoint

        torch.set_num_threads(1)
        self.checkpoint = module_checkpoint(checkpoint)
        self.module = RLModule.from_checkpoint(str(self.checkpoint.resolve()))  # pyarrow: absolute
        self.module.eval()
        self._dist_cls = self.module.get_inference_action_dist_cls()
        self._torch = torch

    def act_rows(self, obs: np.ndarray) -> np.ndarray:
        """The deterministic actions for a batch (n, 12): float32 (n, 2) in [-1, 1]. The
        policy is memoryless: nothing to reset."""
        torch = self._torch
        batch = torch.as_tensor(obs, dtype=torch.float32)
        with torch.no_grad():
            out = self.module.forward_inference({"obs": batch})
            dist = self._dist_cls.from_logits(out["action_dist_inputs"]).to_deterministic()
            action = dist.sample().numpy()
        return np.clip(action, -1.0, 1.0).astype(np.float32)
