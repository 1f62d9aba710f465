"""An SB3 PPO policy file as plain arrays: observation normalisation, MLP, action clip.

:func:`load_policy_weights` reads any stable-baselines3 PPO ``model.zip`` with an MLP actor
(``ActorCriticPolicy`` / ``MlpPolicy``, any hidden sizes, activations tanh, relu, elu or
leaky relu, a flat Box observation and a Box action) and its ``VecNormalize`` statistics,
and returns the deterministic actor exactly as :class:`agents.ppo.PPOAgent` evaluates it:

    o = clip((obs - mean) * scale, -clip_obs, clip_obs)       (float64, then float32)
    h = act_k(W_k h + b_k) for each hidden layer               (float32)
    a = clip(W_a h + b_a, -1, 1)   (tanh first if the policy squashes its output)

The exporters (C, ONNX) are written from this one description. Non-PPO files (A2C, SAC,
anything that is not an SB3 zip) are refused with a ValueError.
"""

from __future__ import annotations

import dataclasses
import json
import os
import pickle
import zipfile
from pathlib import Path

import numpy as np

ACTIVATIONS: tuple[str, ...] = ("tanh", "relu", "elu", "leaky_relu")
"""Hidden-layer activations the exporters support (torch.nn Tanh, ReLU, ELU, LeakyReLU)."""
_PPO_KEYS = ("clip_range", "n_epochs", "gae_lambda")  # in a PPO zip's data, not in A2C's


@dataclasses.dataclass(frozen=True)
class Layer:
    """One dense layer y = act(weight @ x + bias).

    Attributes:
        weight: float32 (n_out, n_in).
        bias: float32 (n_out,).
        activation: one of ``ACTIVATIONS``, or "identity" for the action layer.
        alpha: the ELU alpha or the leaky-relu negative slope (unused otherwise).
    """

    weight: np.ndarray
    bias: np.ndarray
    activation: str
    alpha: float = 0.0


@dataclasses.dataclass(frozen=True)
class PolicyWeights:
    """The deterministic actor of a PPO policy with its observation normalisation.

    Attributes:
        obs_mean: float64 (n_obs,), VecNormalize's running mean (zeros if not normalised).
        obs_scale: float64 (n_obs,), 1 / sqrt(var + epsilon) (ones if not normalised).
        obs_clip: the normalised observation is clipped to +-obs_clip (inf if not).
        normalize: whether VecNormalize normalised observations at all.
        hidden: the hidden layers, first to last.
        action: the action layer (identity activation), n_out = n_actions.
        squash: tanh on the action (SB3's squash_output, used with gSDE).
        source: the model file the weights came from.
        command_history: L, the policy's own commands it takes after the env's
            observation (:mod:`diffdrive_gym.integrations.command_history`; 0: none).
        residual_scale: for a policy that corrects the LQR (:mod:`agents.residual`), the
            scale of its output; its input is the observation, the LQR's command (2),
            then the history, so the env's observation has ``n_obs - 2 - 2 L``
            components. 0: a plain policy (``n_obs - 2 L``).
    """

    obs_mean: np.ndarray
    obs_scale: np.ndarray
    obs_clip: float
    normalize: bool
    hidden: tuple[Layer, ...]
    action: Layer
    squash: bool
    source: str
    command_history: int = 0
    residual_scale: float = 0.0

    @property
    def n_obs(self) -> int:
        """Length of the policy's input: the observation, then 2 L command-history values."""
        return int(self.obs_mean.shape[0])

    @property
    def n_base(self) -> int:
        """Inputs that hold the LQR's command: 2 for a residual policy, else 0."""
        return 2 if self.residual_scale else 0

    @property
    def n_env_obs(self) -> int:
        """Length of the env's observation, ``n_obs - n_base - 2 * command_history``."""
        return self.n_obs - self.n_base - 2 * self.command_history

    @property
    def n_actions(self) -> int:
        """Length of the action vector."""
        return int(self.action.bias.shape[0])

    def act(self, obs: np.ndarray) -> np.ndarray:
        """Reference evaluation in numpy: obs (batch, n_obs) -> float32 (batch, n_actions)."""
        x = np.atleast_2d(np.asarray(obs, dtype=np.float64))
        if self.normalize:
            x = np.clip((x - self.obs_mean) * self.obs_scale, -self.obs_clip, self.obs_clip)
        h = x.astype(np.float32)
        for layer in (*self.hidden, self.action):
            h = h @ layer.weight.T + layer.bias
            if layer.activation == "tanh":
                h = np.tanh(h)
            elif layer.activation == "relu":
                h = np.maximum(h, np.float32(0.0))
            elif layer.activation == "elu":
                h = np.where(h > 0, h, np.float32(layer.alpha) * np.expm1(h))
            elif layer.activation == "leaky_relu":
                h = np.where(h >= 0, h, np.float32(layer.alpha) * h)
        if self.squash:
            h = np.tanh(h)
        return np.clip(h, -1.0, 1.0).astype(np.float32)


def default_stats_path(model_path: str | os.PathLike) -> Path:
    """Where the VecNormalize statistics of a model file are looked for.

    ``vecnormalize.pkl`` beside the model (what ``scripts/train_ppo.py`` writes and
    ``agents.ppo.PPOAgent`` reads by default), else ``<stem>_vecnormalize.pkl`` beside it
    (how the shipped policy is stored).
    """
    model_path = Path(model_path)
    plain = model_path.with_name("vecnormalize.pkl")
    return plain if plain.is_file() else model_path.with_name(f"{model_path.stem}_vecnormalize.pkl")


def check_ppo_file(model_path: str | os.PathLike) -> Path:
    """``model_path`` as a Path if it is an SB3 PPO zip, else ValueError saying why."""
    path = Path(model_path)
    if not path.is_file():
        raise ValueError(f"policy {str(path)!r} is not a file")
    try:
        with zipfile.ZipFile(path) as archive:
            data = json.loads(archive.read("data"))
    except (zipfile.BadZipFile, KeyError, json.JSONDecodeError, UnicodeDecodeError) as error:
        raise ValueError(f"policy {str(path)!r} is not a stable-baselines3 model file "
                         f"({type(error).__name__})") from None
    if not isinstance(data, dict) or not all(key in data for key in _PPO_KEYS):
        raise ValueError(f"policy {str(path)!r} is a stable-baselines3 file but not a PPO "
                         f"model (no {'/'.join(_PPO_KEYS)} in its data)")
    return path


def _activation(module: object) -> tuple[str, float]:
    import torch.nn as nn

    if isinstance(module, nn.Tanh):
        return "tanh", 0.0
    if isinstance(module, nn.ReLU):
        return "relu", 0.0
    if isinstance(module, nn.ELU):
        return "elu", float(module.alpha)
    if isinstance(module, nn.LeakyReLU):
        return "leaky_relu", float(module.negative_slope)
    raise ValueError(f"activation {type(module).__name__} is not supported; supported: "
                     f"{list(ACTIVATIONS)}")


def _dense(module: object) -> tuple[np.ndarray, np.ndarray]:
    weight = module.weight.detach().cpu().numpy().astype(np.float32)
    if module.bias is None:
        bias = np.zeros(weight.shape[0], dtype=np.float32)
    else:
        bias = module.bias.detach().cpu().numpy().astype(np.float32)
    return weight, bias


def load_policy_weights(
    model_path: str | os.PathLike, stats_path: str | os.PathLike | None = None
) -> PolicyWeights:
    """The deterministic actor of an SB3 PPO file and its VecNormalize statistics.

    model_path: an SB3 PPO ``model.zip``; stats_path: its pickled ``VecNormalize``
    (default :func:`default_stats_path`). The command-history length and the residual
    scale come from the training metadata beside the model
    (``agents.ppo.read_command_history``, ``agents.ppo.read_residual``). ValueError
    if either file is missing or not what it should be, or if the policy is not a plain
    MLP actor-critic with a Box action.
    """
    from stable_baselines3 import PPO

    path = check_ppo_file(model_path)
    stats = Path(stats_path) if stats_path is not None else default_stats_path(path)
    if not stats.is_file():
        raise ValueError(f"policy statistics {str(stats)!r} (VecNormalize pickle) is not a file")
    model = PPO.load(path, device="cpu")
    with open(stats, "rb") as handle:
        try:
            normalizer = pickle.load(handle)
        except Exception as error:  # noqa: BLE001 - any unpickling failure means a bad file
            raise ValueError(f"policy statistics {str(stats)!r} could not be read: {error}") \
                from None
    return policy_weights(model, normalizer, path, stats)


def policy_weights(model: object, normalizer: object, path: str | os.PathLike,
                   stats: str | os.PathLike) -> PolicyWeights:
    """:func:`load_policy_weights` of a loaded SB3 PPO ``model`` and its unpickled
    ``VecNormalize`` (``path``, ``stats``: the files they came from, for the metadata
    beside the model and the messages)."""
    import gymnasium as gym
    import torch.nn as nn
    from stable_baselines3.common.distributions import DiagGaussianDistribution
    from stable_baselines3.common.policies import ActorCriticPolicy
    from stable_baselines3.common.torch_layers import FlattenExtractor

    path = Path(path)
    policy = model.policy
    if not isinstance(policy, ActorCriticPolicy):
        raise ValueError(f"policy {str(path)!r}: {type(policy).__name__} is not an "
                         "ActorCriticPolicy (MlpPolicy)")
    if not isinstance(policy.action_dist, DiagGaussianDistribution) or policy.use_sde:
        raise ValueError(f"policy {str(path)!r}: only a diagonal-Gaussian Box action is "
                         f"supported, got {type(policy.action_dist).__name__}")
    extractor = policy.pi_features_extractor if not policy.share_features_extractor \
        else policy.features_extractor
    if not isinstance(extractor, FlattenExtractor):
        raise ValueError(f"policy {str(path)!r}: features extractor "
                         f"{type(extractor).__name__} is not supported (FlattenExtractor only)")
    space = model.observation_space
    if not isinstance(space, gym.spaces.Box) or len(space.shape) != 1:
        raise ValueError(f"policy {str(path)!r}: the observation must be a flat Box, got {space}")
    hidden: list[Layer] = []
    pending: tuple[np.ndarray, np.ndarray] | None = None
    for module in policy.mlp_extractor.policy_net:
        if isinstance(module, nn.Linear):
            if pending is not None:
                hidden.append(Layer(*pending, "identity"))
            pending = _dense(module)
        else:
            if pending is None:
                raise ValueError(f"policy {str(path)!r}: activation without a layer before it")
            name, alpha = _activation(module)
            hidden.append(Layer(*pending, name, alpha))
            pending = None
    if pending is not None:
        hidden.append(Layer(*pending, "identity"))
    action = Layer(*_dense(policy.action_net), "identity")

    if not hasattr(normalizer, "obs_rms") or not hasattr(normalizer, "norm_obs"):
        raise ValueError(f"policy statistics {str(stats)!r} is not a VecNormalize pickle")
    n_obs = space.shape[0]
    normalize = bool(normalizer.norm_obs)
    mean = np.asarray(normalizer.obs_rms.mean, dtype=np.float64)
    scale = 1.0 / np.sqrt(normalizer.obs_rms.var + normalizer.epsilon)
    if mean.shape != (n_obs,) or scale.shape != (n_obs,):
        raise ValueError(f"policy statistics {str(stats)!r} are for {mean.shape} observations, "
                         f"the policy takes ({n_obs},)")
    if not normalize:
        mean, scale = np.zeros(n_obs), np.ones(n_obs)
    clip = float(normalizer.clip_obs) if normalize else float("inf")
    first_in = (hidden[0] if hidden else action).weight.shape[1]
    if first_in != n_obs:
        raise ValueError(f"policy {str(path)!r}: first layer takes {first_in} inputs, not {n_obs}")
    for array in (mean, scale):
        array.setflags(write=False)
    from agents.ppo import read_command_history, read_residual

    history = read_command_history(path)
    residual = read_residual(path)
    n_base = 2 if residual else 0
    if n_obs <= n_base + 2 * history:
        raise ValueError(f"policy {str(path)!r} takes {n_obs} inputs, too few for a command "
                         f"history of {history}" + (" and the LQR's command" if n_base else ""))
    return PolicyWeights(mean, np.asarray(scale, dtype=np.float64), clip, normalize,
                         tuple(hidden), action, bool(policy.squash_output), str(path),
                         history, residual["scale"] if residual else 0.0)
