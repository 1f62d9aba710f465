"""RLlib (Ray) glue: env routes into the workers, env_config checks, a PPO config.

Nothing here imports ray at module level: ``import diffdrive_gym.integrations.rllib`` works without
Ray installed (the helpers that need it import it inside). Ray lives in its own virtual
environment (``nox -s rllib``) because ``ray[rllib]`` pins an older gymnasium.

How the env reaches RLlib's env runners (``ENV_ROUTES``); the workers are fresh
processes that never imported ``diffdrive_gym``, so the bare id ``"DiffDriveLine-v0"``
fails there with ``NameNotFound`` unless one of these is used:

- ``"module"``: the module-qualified id ``"diffdrive_gym:DiffDriveLine-v0"``; gymnasium
  imports ``diffdrive_gym`` (which registers the ids) before looking the id up.
- ``"register_env"``: ``ray.tune.register_env`` under the name ``"diffdrive/<id>"``;
  the creator builds the native vector env itself from the env_config.
- ``"setup_hook"``: the bare id plus ``runtime_env={"worker_process_setup_hook":
  "diffdrive_gym.integrations.rllib.worker_setup"}`` given to ``ray.init``: every worker imports the
  package (registering the ids) at start-up.

``env_config`` maps one to one onto the env's constructor keywords (those of the
registered *vector* entry point, less ``num_envs`` and ``render_mode``), e.g.
``{"motor_constant_range": (0.9, 1.1), "v_ref": 2.0}``; :func:`validate_env_config`
rejects unknown keys before any worker starts.

Joining a running cluster needs the cluster's token (Ray's token authentication, on for
every cluster by default from Ray 2.61): :func:`check_cluster_token` names what is missing
(``RAY_AUTH_TOKEN``, ``RAY_AUTH_TOKEN_PATH``, ``~/.ray/auth_token``) before ``ray.init``.
"""

from __future__ import annotations

import importlib
import inspect
import os
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import diffdrive_gym

ENV_ROUTES: tuple[str, ...] = ("module", "register_env", "setup_hook")
RLLIB_ENV_PREFIX = "diffdrive/"  # register_env names: "diffdrive/DiffDriveLine-v0"
EXCLUDED_KEYS = ("self", "num_envs", "render_mode")  # set by RLlib / useless in workers
THREAD_VARS = ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS",
               "NUMBA_NUM_THREADS")
DEFAULT_HYPERPARAMS = Path(__file__).resolve().with_name("rllib_ppo.yml")
"""The committed RLlib PPO settings, shipped with the package."""
AUTH_MODE_ENV_VAR = "RAY_AUTH_MODE"  # Ray's token authentication: "token" / "disabled"
TOKEN_ENV_VAR = "RAY_AUTH_TOKEN"  # the token itself
TOKEN_PATH_ENV_VAR = "RAY_AUTH_TOKEN_PATH"  # a file holding it
DEFAULT_TOKEN_FILE = "~/.ray/auth_token"  # where Ray looks without either variable
MODULE_PATH = ("learner_group", "learner", "rl_module", "default_policy")
"""Where an Algorithm checkpoint keeps the policy's RLModule (ray 2.5x/2.6x layout)."""


def bare_id(env_id: str) -> str:
    """``"diffdrive_gym:DiffDriveLine-v0"`` -> ``"DiffDriveLine-v0"`` (others unchanged)."""
    return env_id.split(":", 1)[1] if ":" in env_id else env_id


def qualified_id(env_id: str) -> str:
    """The module-qualified id, ``"diffdrive_gym:<id>"``, that workers can resolve."""
    return env_id if ":" in env_id else f"diffdrive_gym:{env_id}"


def _resolve(entry_point: str | Callable[..., Any]) -> Callable[..., Any]:
    if callable(entry_point):
        return entry_point
    module, _, attr = entry_point.partition(":")
    return getattr(importlib.import_module(module), attr)


def env_constructor_keys(env_id: str = diffdrive_gym.ENV_ID) -> tuple[str, ...]:
    """The env_config keys ``env_id`` accepts: its vector entry point's keyword arguments.

    Resolved through gymnasium's registry (``gym.spec(id).vector_entry_point``), so a
    new constructor argument is a valid key with no change here. Raises ValueError for an
    id that is not registered or has no vector entry point.
    """
    try:
        spec = gym.spec(bare_id(env_id))
    except gym.error.Error as error:
        raise ValueError(f"unknown env id {env_id!r}: {error}") from None
    if spec.vector_entry_point is None:
        raise ValueError(f"{env_id!r} has no vector_entry_point: RLlib runs the native "
                         "vector env (gym_env_vectorize_mode='vector_entry_point')")
    env_class = _resolve(spec.vector_entry_point)
    keywords = getattr(env_class, "constructor_keywords", None)
    if keywords is not None:  # a diffdrive-gym env: its arguments and its task's settings
        names = keywords()
    else:
        names = [p.name for p in inspect.signature(env_class).parameters.values()
                 if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)]
    return tuple(name for name in names if name not in EXCLUDED_KEYS)


def validate_env_config(env_id: str, env_config: Mapping[str, Any] | None) -> dict[str, Any]:
    """``env_config`` as a plain dict, or ValueError naming unknown keys and allowed ones.

    Only the keys are checked here; the values are checked by the env's constructor,
    which :func:`check_env_config` runs once in the driver.
    """
    env_config = dict(env_config or {})
    allowed = env_constructor_keys(env_id)
    unknown = sorted(set(env_config) - set(allowed))
    if unknown:
        raise ValueError(f"env_config for {bare_id(env_id)!r} has unknown key(s) {unknown}; "
                         f"allowed (the env constructor's keywords): {list(allowed)}")
    return env_config


def check_env_config(env_id: str, env_config: Mapping[str, Any] | None) -> dict[str, Any]:
    """Validate keys, then build one 1-env vector env in the driver so bad *values* fail
    here (the constructor's own ValueError) rather than inside a remote worker."""
    env_config = validate_env_config(env_id, env_config)
    env = make_vector_env(bare_id(env_id), 1, env_config)
    env.close()
    return env_config


def make_vector_env(env_id: str, num_envs: int, env_config: Mapping[str, Any]) -> gym.Env:
    """The project's native vector env: ``gym.make_vec(..., "vector_entry_point")``."""
    return gym.make_vec(bare_id(env_id), num_envs=num_envs,
                        vectorization_mode="vector_entry_point", **dict(env_config))


def _rllib_creator(env_id: str) -> Callable[[Mapping[str, Any]], gym.Env]:
    """An RLlib env creator for ``register_env``: it receives env_config (+ num_envs)."""

    def create(config: Mapping[str, Any]) -> gym.Env:
        kwargs = dict(config)
        num_envs = int(kwargs.pop("num_envs", 1))
        return make_vector_env(env_id, num_envs, kwargs)

    return create


def register_rllib_env(env_id: str = diffdrive_gym.ENV_ID) -> str:
    """``ray.tune.register_env`` the native vector env; returns the RLlib name to use."""
    from ray.tune.registry import register_env

    name = RLLIB_ENV_PREFIX + bare_id(env_id)
    register_env(name, _rllib_creator(bare_id(env_id)))
    return name


def worker_setup() -> None:
    """``worker_process_setup_hook`` for ``ray.init``: register the ids in each worker."""
    diffdrive_gym.register()
    small_machine_threads()


def env_for_route(env_id: str, route: str) -> str:
    """The ``config.environment(env=...)`` value for one of ``ENV_ROUTES``."""
    if route not in ENV_ROUTES:
        raise ValueError(f"unknown env route {route!r}; choose one of {list(ENV_ROUTES)}")
    if route == "module":
        return qualified_id(env_id)
    if route == "register_env":
        return register_rllib_env(env_id)
    return bare_id(env_id)


def small_machine_threads(n: int = 1) -> None:
    """One intra-op thread for torch / BLAS / numba (on 2 cores torch's default thread
    count makes RLlib training 3-4x slower). Environment variables are set only where the
    user did not set them; torch's thread count is set if torch is already imported."""
    for var in THREAD_VARS:
        os.environ.setdefault(var, str(n))
    import sys

    if "torch" in sys.modules:
        torch = sys.modules["torch"]
        torch.set_num_threads(int(os.environ["OMP_NUM_THREADS"]))


def runtime_env(route: str = "module") -> dict[str, Any]:
    """The ``runtime_env`` for ``ray.init``: thread caps for every worker (+ the hook)."""
    env: dict[str, Any] = {"env_vars": {var: os.environ.get(var, "1") for var in THREAD_VARS}}
    if route == "setup_hook":
        env["worker_process_setup_hook"] = "diffdrive_gym.integrations.rllib.worker_setup"
    return env


def token_auth_enabled() -> bool:
    """Whether this process's Ray authenticates with a token, as Ray itself reads
    ``RAY_AUTH_MODE`` (``token`` / ``disabled``): unset means ``token`` from Ray 2.61 on
    (every cluster), ``disabled`` for a driver joining a cluster in 2.52-2.60; Ray before
    2.52 has no token authentication. A bad ``RAY_AUTH_MODE`` is Ray's ValueError."""
    try:
        from ray._raylet import AuthenticationMode, get_authentication_mode
    except ImportError:  # Ray < 2.52
        return False
    return get_authentication_mode() == AuthenticationMode.TOKEN


def _holds_token(path: Path) -> bool:
    try:
        return bool(path.read_text().strip())
    except OSError:
        return False


def cluster_token_source() -> str | None:
    """Where Ray will take the cluster's token from, in Ray's order: ``RAY_AUTH_TOKEN``,
    the file ``RAY_AUTH_TOKEN_PATH`` names, ``~/.ray/auth_token``; None when none holds
    one. ValueError when ``RAY_AUTH_TOKEN_PATH`` names a missing or empty file (Ray refuses
    that too, rather than falling back to ``~/.ray/auth_token``)."""
    if os.environ.get(TOKEN_ENV_VAR, "").strip():
        return TOKEN_ENV_VAR
    named = os.environ.get(TOKEN_PATH_ENV_VAR)
    if named:
        if not _holds_token(Path(named)):
            raise ValueError(f"{TOKEN_PATH_ENV_VAR}={named}: no such file, or it is empty; "
                             "it must hold the cluster's token (`ray get-auth-token` on the "
                             "head node prints it)")
        return f"{TOKEN_PATH_ENV_VAR}={named}"
    default = Path(DEFAULT_TOKEN_FILE).expanduser()
    return str(default) if _holds_token(default) else None


def check_cluster_token() -> str | None:
    """Before joining a running cluster (``ray.init(address=...)``): where the token comes
    from (:func:`cluster_token_source`), or None when token authentication is off.

    Raises ValueError naming ``RAY_AUTH_TOKEN``, ``RAY_AUTH_TOKEN_PATH`` and
    ``~/.ray/auth_token`` when it is on and none of them holds a token, instead of Ray's
    ``AuthenticationError`` from inside ``ray.init``.
    """
    if not token_auth_enabled():
        return None
    source = cluster_token_source()
    if source is None:
        mode = os.environ.get(AUTH_MODE_ENV_VAR)
        why = f"{AUTH_MODE_ENV_VAR}={mode}" if mode else \
            f"{AUTH_MODE_ENV_VAR} unset: token, the default since Ray 2.61"
        raise ValueError(
            f"Ray's token authentication is on ({why}) but this "
            f"machine has no token for the cluster: {TOKEN_ENV_VAR} and "
            f"{TOKEN_PATH_ENV_VAR} are unset and {Path(DEFAULT_TOKEN_FILE).expanduser()} "
            "is missing or empty. Copy the head node's token (`ray get-auth-token` there prints "
            f"it) to {DEFAULT_TOKEN_FILE} here, or export {TOKEN_PATH_ENV_VAR}=FILE holding "
            f"it; a cluster started with {AUTH_MODE_ENV_VAR}=disabled needs "
            f"{AUTH_MODE_ENV_VAR}=disabled here too")
    return source


def load_hyperparams(path: str | os.PathLike | None = None,
                     env_id: str = diffdrive_gym.ENV_ID) -> dict[str, Any]:
    """The ``env_id`` entry of the RLlib PPO YAML (``DEFAULT_HYPERPARAMS``, package data)."""
    import yaml

    path = Path(path or DEFAULT_HYPERPARAMS)
    with open(path) as handle:
        config = yaml.safe_load(handle)
    key = bare_id(env_id)
    if key not in config:
        raise ValueError(f"{path} has no entry {key!r}; it has {sorted(config)}")
    return dict(config[key])


def _infos(episode: Any) -> list[dict[str, Any]]:
    return [info for info in episode.get_infos() if "motor_constants" in info]


def log_motor_constants(*, episode: Any, metrics_logger: Any = None, **_: Any) -> None:
    """``on_episode_start`` callback: the new episode's K1, K2 (N m/A, from the reset info).

    Logged as ``motor_constant_min`` / ``motor_constant_max`` (min / max over the
    iteration), so a changed ``motor_constant_range`` is visible in the training results.
    """
    infos = _infos(episode)
    if metrics_logger is None or not infos:
        return
    constants = np.asarray(infos[0]["motor_constants"], dtype=np.float64)
    metrics_logger.log_value("motor_constant_min", float(np.min(constants)), reduce="min")
    metrics_logger.log_value("motor_constant_max", float(np.max(constants)), reduce="max")


def log_episode_stats(*, episode: Any, metrics_logger: Any = None, **_: Any) -> None:
    """``on_episode_end`` callback: ``mean_abs_cross_track_error``, the episode's mean
    |e| (m), averaged over episodes."""
    infos = _infos(episode)
    if metrics_logger is None or not infos:
        return
    errors = np.abs([float(info["cross_track_error"]) for info in infos])
    metrics_logger.log_value("mean_abs_cross_track_error", float(np.mean(errors)))


def ppo_config(
    env_id: str = diffdrive_gym.ENV_ID,
    env_config: Mapping[str, Any] | None = None,
    *,
    num_env_runners: int = 1,
    envs_per_runner: int = 64,
    seed: int | None = 0,
    hyperparams: Mapping[str, Any] | None = None,
    route: str = "module",
    runner_resources: Mapping[str, float] | None = None,
    episode_stats: bool = True,
    normalize_actions: bool = False,
    vectorize_mode: str = "vector_entry_point",
) -> Any:
    """An RLlib ``PPOConfig`` (new API stack) on the native vector env.

    Args:
        env_id: a registered id, bare or module-qualified.
        env_config: the env's constructor keywords (checked by :func:`check_env_config`).
        num_env_runners: remote sampling actors, 1 CPU each; 0 samples in the driver.
        envs_per_runner: sub-envs of each runner's native vector env.
        seed: RLlib's seed (runners seed their envs from it).
        hyperparams: PPO settings (``DEFAULT_HYPERPARAMS``'s keys); default: that file.
        route: how workers find the env, one of ``ENV_ROUTES``.
        runner_resources: custom Ray resources per env runner (e.g. ``{"worker_node": 1}``
            to place the runners on a node started with that resource).
        normalize_actions: RLlib's action (un)squashing; off by default: the action
            space is already [-1, 1] and the env clips (on only for comparisons).
        vectorize_mode: ``gym_env_vectorize_mode``; "vector_entry_point" (default) runs
            the native vector env, "sync" RLlib's SyncVectorEnv of single envs.
        episode_stats: log :func:`log_motor_constants` and :func:`log_episode_stats` per
            episode (the callbacks import this module, hence ``diffdrive_gym``, in the
            workers: turn them off to test an env route on its own).
    """
    from ray.rllib.algorithms.ppo import PPOConfig
    from ray.rllib.core.rl_module.default_model_config import DefaultModelConfig

    env_config = check_env_config(env_id, env_config)
    hp = dict(load_hyperparams(env_id=env_id) if hyperparams is None else hyperparams)
    model = dict(hp.pop("model", {}))
    for key in ("num_env_runners", "envs_per_runner", "timesteps"):
        hp.pop(key, None)  # script-level defaults, not PPO settings
    rollout = int(hp.pop("rollout_fragment_length", 0))
    if "train_batch_size_per_learner" not in hp and rollout:
        hp["train_batch_size_per_learner"] = rollout * envs_per_runner * max(num_env_runners, 1)
    if "minibatch_size" in hp and "train_batch_size_per_learner" in hp:  # small test runs
        hp["minibatch_size"] = min(hp["minibatch_size"], hp["train_batch_size_per_learner"])
    config = (
        PPOConfig()
        .environment(env_for_route(env_id, route), env_config=env_config,
                     normalize_actions=normalize_actions, clip_actions=False)
        .env_runners(num_env_runners=num_env_runners, num_envs_per_env_runner=envs_per_runner,
                     gym_env_vectorize_mode=vectorize_mode,
                     num_cpus_per_env_runner=1,
                     custom_resources_per_env_runner=dict(runner_resources or {}),
                     rollout_fragment_length="auto")
        .learners(num_learners=0)
        .training(**hp)
        .rl_module(model_config=DefaultModelConfig(**model))
        .debugging(seed=seed)
    )
    if episode_stats:
        config = config.callbacks(on_episode_start=log_motor_constants,
                                  on_episode_end=log_episode_stats)
    return config


def module_checkpoint(checkpoint: str | os.PathLike) -> Path:
    """The RLModule directory inside an Algorithm checkpoint (or the directory itself if
    it already is one); ValueError if neither."""
    root = Path(checkpoint)
    for candidate in (root.joinpath(*MODULE_PATH), root):
        if (candidate / "module_state.pkl").is_file() or \
                any(candidate.glob("module_state*")):
            return candidate
    raise ValueError(f"{str(root)!r} is not an RLlib Algorithm or RLModule checkpoint "
                     f"(no {'/'.join(MODULE_PATH)}/module_state*)")
