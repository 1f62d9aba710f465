"""The real clients of the env (issue 7): Gymnasium's checker and vector wrappers, TorchRL,
stable-baselines3, and bitwise reproducibility whatever happened before.

Each test states one rule of the contract these clients rely on. The references are the
clients' own implementations: Gymnasium's ``SyncVectorEnv``/``AsyncVectorEnv`` over
``gym.make`` envs for the vector contract (infos with ``_key`` masks, autoreset modes,
``get_attr``/``set_attr``/``call``, ``render``), TorchRL's ``check_env_specs``, SB3's
``DummyVecEnv`` semantics for ``indices``.

Small limits (|e| < 0.4 m, |psi| < 0.8 rad, 25 steps) make episodes end often, by both
termination kinds and by truncation. Every client is a hard dependency of this file
(``dev`` extra): nothing is skipped.
"""

from __future__ import annotations

import numbers
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode
from test_vector_env import random_actions

import diffdrive_gym  # noqa: F401  (registers the env ids)

ENV_ID = "DiffDriveLine-v0"
SHORT = dict(max_cross_track=0.4, start_offset=0.3, max_heading_error=0.8, start_heading=0.3)
MAX_STEPS = 25
N_ENVS = 3
SEED = 11
N_STEPS = 90
DEFAULT_RANGE = (0.95, 1.05)
WIDE_RANGE = (0.9, 1.1)
STRAIGHT = {"motor_constants": (1.0, 1.0), "initial_pose": (0.0, 0.0, 0.0)}
MODES = (AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP, AutoresetMode.DISABLED)
SPIN = (1.0, -1.0)  # turns on the spot: a heading termination within a few steps


# ------------------------------------------------------------------ helpers, fixtures


# random_actions(n_steps, n_envs): the vector-env tests' action sequences (terminations
# of both kinds and truncations)


def make_vector(
    mode: str = "vector_entry_point",
    n_envs: int = N_ENVS,
    autoreset_mode: AutoresetMode = AutoresetMode.NEXT_STEP,
    **kwargs,
) -> gym.vector.VectorEnv:
    """``gym.make_vec`` in any vectorisation mode with the short limits. Gymnasium passes
    ``autoreset_mode`` to a custom vector entry point as a keyword argument, and to
    Sync/AsyncVectorEnv through ``vector_kwargs``."""
    kwargs = {**SHORT, "max_episode_steps": MAX_STEPS, **kwargs}
    if mode == "vector_entry_point":
        return gym.make_vec(ENV_ID, n_envs, vectorization_mode=mode,
                            autoreset_mode=autoreset_mode, **kwargs)
    vector_kwargs = {"autoreset_mode": autoreset_mode}
    if mode == "async":
        # ``import torchrl`` (below) makes "spawn" the default start method for the rest of
        # the session; spawned workers re-import the package (~5x slower on shared cores).
        vector_kwargs["context"] = "fork"
    return gym.make_vec(ENV_ID, n_envs, vectorization_mode=mode,
                        vector_kwargs=vector_kwargs, **kwargs)


@pytest.fixture
def single_env():
    env = gym.make(ENV_ID, max_episode_steps=MAX_STEPS, **SHORT)
    yield env
    env.close()


@pytest.fixture
def native():
    env = make_vector()
    yield env
    env.close()


@pytest.fixture
def native_rgb():
    env = make_vector(render_mode="rgb_array")
    yield env
    env.close()


@pytest.fixture
def sync_rgb():
    env = make_vector("sync", render_mode="rgb_array")
    yield env
    env.close()


def assert_infos_equal(ours: dict, reference: dict, where: str) -> None:
    """Same keys, same masks, same dtypes, same values where the mask is set (recursing
    into nested dicts such as SAME_STEP's ``final_info``)."""
    assert set(ours) == set(reference), \
        f"{where}: info keys differ: {sorted(set(ours) ^ set(reference))}"
    for key, value in reference.items():
        mine = ours[key]
        if isinstance(value, dict):
            assert isinstance(mine, dict), f"{where}: info[{key!r}] is not a dict"
            assert_infos_equal(mine, value, f"{where}[{key!r}]")
            continue
        assert isinstance(mine, np.ndarray), f"{where}: info[{key!r}] is {type(mine)}"
        assert mine.dtype == value.dtype, f"{where}: info[{key!r}] dtype {mine.dtype} != " \
                                          f"{value.dtype}"
        assert mine.shape == value.shape, f"{where}: info[{key!r}] shape {mine.shape}"
        mask = reference.get(f"_{key}", np.ones(len(value), dtype=bool))
        for j in np.flatnonzero(mask):
            np.testing.assert_array_equal(np.asarray(mine[j]), np.asarray(value[j]),
                                          err_msg=f"{where}: info[{key!r}][{j}]")


def assert_numpy_info(info: dict, where: str) -> None:
    """Every value a numpy scalar or array of numbers or bools (nested dicts allowed)."""
    for key, value in info.items():
        if isinstance(value, dict):
            assert_numpy_info(value, f"{where}[{key!r}]")
            continue
        assert isinstance(value, (np.ndarray, np.generic)), \
            f"{where}: info[{key!r}] is a Python {type(value).__name__}, not numpy"
        dtype = np.asarray(value).dtype
        assert dtype.kind in "biuf", f"{where}: info[{key!r}] has dtype {dtype}"


def assert_masked(infos: dict, where: str) -> None:
    """Every key has a boolean ``_key`` mask of shape (num_envs,); values (except nested
    dicts such as ``final_info``, checked recursively) have a leading num_envs axis."""
    for key, value in infos.items():
        if key.startswith("_"):
            continue
        mask = infos.get(f"_{key}")
        assert mask is not None, f"{where}: info[{key!r}] has no '_{key}' mask"
        assert mask.dtype == np.bool_ and mask.shape == (N_ENVS,), f"{where}: _{key}"
        if isinstance(value, dict):
            assert_masked(value, f"{where}[{key!r}]")
        else:
            assert len(value) == N_ENVS, f"{where}: info[{key!r}] has {len(value)} rows"


def run_episode_ends(env, actions: np.ndarray, autoreset_mode: AutoresetMode):
    """Reset with SEED and step through ``actions``; yields (obs, reward, terminated,
    truncated, infos) after the reset (reward etc. None) and after every step. DISABLED:
    the rows that ended are reset with ``options={"reset_mask": ...}`` (their own
    generators, seed=None), and that reset's (obs, infos) is yielded too."""
    obs, infos = env.reset(seed=SEED)
    yield obs, None, None, None, infos
    for step_actions in actions:
        obs, reward, terminated, truncated, infos = env.step(step_actions)
        yield obs, reward, terminated, truncated, infos
        done = terminated | truncated
        if autoreset_mode == AutoresetMode.DISABLED and done.any():
            obs, infos = env.reset(options={"reset_mask": done.copy()})
            yield obs, None, None, None, infos


def k_draws(env, n_resets: int, seed: int = 0) -> np.ndarray:
    """(n_resets, num_envs, 2) motor constants of consecutive episodes of a vector env."""
    draws = []
    for k in range(n_resets):
        _, infos = env.reset(seed=seed if k == 0 else None)
        draws.append(np.asarray(infos["motor_constants"], dtype=np.float64))
    return np.stack(draws)


def assert_drawn_from(draws: np.ndarray, new: tuple, old: tuple) -> None:
    assert np.all((draws >= new[0]) & (draws <= new[1])), f"K outside {new}: {draws}"
    assert np.any((draws < old[0]) | (draws > old[1])), \
        f"no K outside the old range {old} in {draws.size} draws: the new range was not used"


# ------------------------------------------------------------------ Gymnasium: single env


@pytest.mark.parametrize("render_mode", [None, "rgb_array"])
def test_check_env_is_silent(render_mode) -> None:
    from gymnasium.utils.env_checker import check_env

    env = gym.make(ENV_ID, render_mode=render_mode)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped)
    env.close()


def test_single_env_info_values_are_numpy_and_reason_is_a_named_code(single_env) -> None:
    from diffdrive_gym.tasks import TERMINATION_REASONS

    assert isinstance(TERMINATION_REASONS, tuple)
    assert all(isinstance(name, str) and name for name in TERMINATION_REASONS)
    assert len(set(TERMINATION_REASONS)) == len(TERMINATION_REASONS)
    _, info = single_env.reset(seed=0, options=STRAIGHT)
    assert_numpy_info(info, "reset")
    running = info["termination_reason"]
    assert isinstance(running, np.integer) and np.ndim(running) == 0
    for t in range(MAX_STEPS):
        _, reward, terminated, truncated, info = single_env.step(np.array(SPIN, np.float32))
        assert_numpy_info(info, f"step {t}")
        assert isinstance(info["termination_reason"], np.integer)
        if terminated:
            break
        assert info["termination_reason"] == running
    assert terminated, "spinning on the spot must end the episode on heading error"
    name = TERMINATION_REASONS[int(info["termination_reason"])]
    assert info["termination_reason"] != running
    assert "heading" in name, name
    assert isinstance(reward, numbers.Real)


def test_set_wrapper_attr_reaches_the_single_env(single_env) -> None:
    assert tuple(single_env.get_wrapper_attr("motor_constant_range")) == DEFAULT_RANGE
    single_env.set_wrapper_attr("motor_constant_range", WIDE_RANGE)
    assert tuple(single_env.unwrapped.motor_constant_range) == WIDE_RANGE
    assert "motor_constant_range" not in vars(single_env), "landed on the outer wrapper"
    draws = []
    for k in range(12):
        _, info = single_env.reset(seed=100 if k == 0 else None)
        draws.append(info["motor_constants"])
    assert_drawn_from(np.array(draws), WIDE_RANGE, DEFAULT_RANGE)


# ------------------------------------------------------------------ Gymnasium: vector env


@pytest.mark.parametrize("autoreset_mode", MODES, ids=lambda m: m.name)
def test_native_reports_its_autoreset_mode(autoreset_mode) -> None:
    env = make_vector(autoreset_mode=autoreset_mode)
    assert env.unwrapped.autoreset_mode == autoreset_mode
    assert env.metadata["autoreset_mode"] == autoreset_mode
    assert isinstance(env.metadata["autoreset_mode"], AutoresetMode)
    env.close()


def test_native_default_autoreset_mode_is_next_step() -> None:
    env = gym.make_vec(ENV_ID, 2, vectorization_mode="vector_entry_point")
    assert env.unwrapped.autoreset_mode == AutoresetMode.NEXT_STEP
    assert env.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    env.close()


@pytest.mark.parametrize("autoreset_mode", MODES, ids=lambda m: m.name)
def test_native_equals_sync_equals_async_bitwise(autoreset_mode) -> None:
    """obs, rewards, terminated, truncated and infos (keys, ``_key`` masks, dtypes,
    values; SAME_STEP's ``final_obs``/``final_info``) of the native env equal Gymnasium's
    Sync and Async vector envs of single envs, across many episode ends."""
    actions = random_actions(N_STEPS, N_ENVS)
    envs = {mode: make_vector(mode, autoreset_mode=autoreset_mode)
            for mode in ("vector_entry_point", "sync", "async")}
    runs = {mode: run_episode_ends(env, actions, autoreset_mode) for mode, env in envs.items()}
    n_terminated = n_truncated = 0
    try:
        for t, (ours, sync, asyn) in enumerate(zip(*runs.values(), strict=True)):
            for name, reference in (("sync", sync), ("async", asyn)):
                where = f"{autoreset_mode.name} item {t} vs {name}"
                np.testing.assert_array_equal(ours[0], reference[0], err_msg=f"{where}: obs")
                assert ours[0].dtype == reference[0].dtype == np.float32
                for k, what in ((1, "reward"), (2, "terminated"), (3, "truncated")):
                    if reference[k] is None:
                        assert ours[k] is None
                        continue
                    assert isinstance(ours[k], np.ndarray), f"{where}: {what}"
                    assert ours[k].dtype == reference[k].dtype, f"{where}: {what} dtype"
                    np.testing.assert_array_equal(ours[k], reference[k],
                                                  err_msg=f"{where}: {what}")
                assert_infos_equal(ours[4], reference[4], where)
            if ours[2] is not None:
                n_terminated += int(ours[2].sum())
                n_truncated += int(ours[3].sum())
    finally:
        for env in envs.values():
            env.close()
    assert n_terminated >= 3 and n_truncated >= 1, (n_terminated, n_truncated)


@pytest.mark.parametrize("autoreset_mode", MODES, ids=lambda m: m.name)
def test_native_vector_infos_are_masked_numpy_arrays(autoreset_mode) -> None:
    from diffdrive_gym.tasks import TERMINATION_REASONS

    env = make_vector(autoreset_mode=autoreset_mode)
    for t, (*_, infos) in enumerate(run_episode_ends(env, random_actions(40, N_ENVS),
                                                     autoreset_mode)):
        for key in ("pose", "cross_track_error", "heading_error", "motor_constants",
                    "termination_reason"):
            assert key in infos, f"item {t}: no info[{key!r}]"
        top = {k: v for k, v in infos.items() if k not in ("final_obs", "final_info")}
        assert_numpy_info(top, f"item {t}")
        assert_masked(infos, f"item {t}")
        codes = infos["termination_reason"]
        assert np.issubdtype(codes.dtype, np.integer)
        assert np.all((codes >= 0) & (codes < len(TERMINATION_REASONS)))
    env.close()


def test_native_render_returns_one_frame_per_env(native_rgb, sync_rgb) -> None:
    actions = random_actions(5, N_ENVS)
    for env in (native_rgb, sync_rgb):
        env.reset(seed=SEED)
        for step_actions in actions:
            env.step(step_actions)
    frames, reference = native_rgb.render(), sync_rgb.render()
    assert isinstance(frames, tuple) and len(frames) == N_ENVS, \
        f"render() must return a tuple of {N_ENVS} frames, got {type(frames).__name__}"
    for j, (frame, ref) in enumerate(zip(frames, reference, strict=True)):
        assert isinstance(frame, np.ndarray) and frame.dtype == np.uint8
        assert frame.ndim == 3 and frame.shape[2] == 3
        np.testing.assert_array_equal(frame, ref, err_msg=f"frame of env {j}")


def test_native_call_render_is_render(native_rgb) -> None:
    native_rgb.reset(seed=SEED)
    frames = native_rgb.call("render")
    assert isinstance(frames, tuple) and len(frames) == N_ENVS
    for frame, ref in zip(frames, native_rgb.render(), strict=True):
        np.testing.assert_array_equal(frame, ref)


def test_vector_record_video_writes_a_video(native_rgb, tmp_path) -> None:
    from gymnasium.wrappers.vector import RecordVideo

    folder = tmp_path / "videos"
    env = RecordVideo(native_rgb, video_folder=str(folder), episode_trigger=lambda e: e == 0)
    env.reset(seed=SEED)
    for step_actions in random_actions(MAX_STEPS + 3, N_ENVS):
        env.step(step_actions)  # env 0's first episode ends by MAX_STEPS at the latest
    env.close()
    videos = list(folder.glob("*.mp4"))
    assert videos and videos[0].stat().st_size > 0, list(folder.iterdir())


def test_vector_human_rendering_runs(native_rgb, monkeypatch) -> None:
    from gymnasium.wrappers.vector import HumanRendering

    monkeypatch.setenv("SDL_VIDEODRIVER", "dummy")
    monkeypatch.setenv("SDL_AUDIODRIVER", "dummy")
    env = HumanRendering(native_rgb)
    env.reset(seed=SEED)
    for step_actions in random_actions(3, N_ENVS):
        env.step(step_actions)
    assert env.window is not None
    env.close()


@pytest.mark.parametrize("mode", ["vector_entry_point", "sync"])
def test_vector_numpy_to_torch(mode) -> None:
    import torch
    from gymnasium.wrappers.vector import NumpyToTorch

    env = NumpyToTorch(make_vector(mode))
    obs, infos = env.reset(seed=SEED)
    assert isinstance(obs, torch.Tensor) and obs.shape == (N_ENVS, 12)
    ended = False
    for step_actions in random_actions(MAX_STEPS + 2, N_ENVS):
        obs, reward, terminated, truncated, infos = env.step(torch.as_tensor(step_actions))
        assert isinstance(obs, torch.Tensor) and isinstance(reward, torch.Tensor)
        assert isinstance(terminated, torch.Tensor) and isinstance(truncated, torch.Tensor)
        assert isinstance(infos["cross_track_error"], torch.Tensor)
        ended |= bool((terminated | truncated).any())
    assert ended
    env.close()


def test_vector_record_episode_statistics_matches_sync() -> None:
    from gymnasium.wrappers.vector import RecordEpisodeStatistics

    envs = [RecordEpisodeStatistics(make_vector(mode)) for mode in ("vector_entry_point",
                                                                    "sync")]
    for env in envs:
        env.reset(seed=SEED)
    n_episodes = 0
    for t, step_actions in enumerate(random_actions(N_STEPS, N_ENVS)):
        (*_, ours), (*_, ref) = (env.step(step_actions) for env in envs)
        assert ("episode" in ours) == ("episode" in ref), f"step {t}"
        if "episode" in ref:
            np.testing.assert_array_equal(ours["_episode"], ref["_episode"])
            mask = ref["_episode"]
            for stat in ("r", "l"):
                np.testing.assert_array_equal(ours["episode"][stat][mask],
                                              ref["episode"][stat][mask])
            assert np.all(ours["episode"]["l"][mask] <= MAX_STEPS)
            n_episodes += int(mask.sum())
    assert n_episodes >= 4
    for env in envs:
        env.close()


def test_vector_normalize_observation_matches_sync() -> None:
    from gymnasium.wrappers.vector import NormalizeObservation

    envs = [NormalizeObservation(make_vector(mode)) for mode in ("vector_entry_point",
                                                                 "sync")]
    first = [env.reset(seed=SEED)[0] for env in envs]
    np.testing.assert_array_equal(*first)
    for t, step_actions in enumerate(random_actions(MAX_STEPS + 5, N_ENVS)):
        obs, ref = (env.step(step_actions)[0] for env in envs)
        assert np.all(np.isfinite(obs))
        np.testing.assert_array_equal(obs, ref, err_msg=f"step {t}")
    for env in envs:
        env.close()


def test_next_step_ignores_the_action_of_a_row_being_reset() -> None:
    env = gym.make_vec(ENV_ID, 2, vectorization_mode="vector_entry_point",
                       autoreset_mode=AutoresetMode.NEXT_STEP)
    env.reset(seed=SEED, options=STRAIGHT)
    actions = np.array([SPIN, (0.5, 0.5)], dtype=np.float32)
    for _ in range(100):
        _, _, terminated, truncated, _ = env.step(actions)
        if terminated[0] or truncated[0]:
            break
    assert terminated[0] and not (terminated[1] or truncated[1])
    nan_in_resetting_row = np.array([(np.nan, np.nan), (0.5, 0.5)], dtype=np.float32)
    obs, reward, terminated, truncated, _ = env.step(nan_in_resetting_row)  # no ValueError
    assert reward[0] == 0.0 and not terminated[0] and not truncated[0]
    assert np.all(np.isfinite(obs))
    nan_in_running_row = np.array([(0.5, 0.5), (np.nan, 0.5)], dtype=np.float32)
    with pytest.raises(ValueError):
        env.step(nan_in_running_row)
    env.close()


def test_native_get_attr_set_attr_call_as_sync_vector_env(native) -> None:
    """Gymnasium's semantics: get_attr/call return a tuple with one entry per sub-env;
    set_attr takes one value for every env, or a list/tuple of num_envs values."""
    reference = make_vector("sync")
    for env in (native, reference):
        got = env.get_attr("motor_constant_range")
        assert isinstance(got, tuple) and len(got) == N_ENVS
        assert all(tuple(v) == DEFAULT_RANGE for v in got)
        called = env.call("motor_constant_range")  # not callable: its value, per env
        assert isinstance(called, tuple) and [tuple(v) for v in called] == [DEFAULT_RANGE] * 3
        env.set_attr("motor_constant_range", [WIDE_RANGE] * N_ENVS)
        assert [tuple(v) for v in env.get_attr("motor_constant_range")] == [WIDE_RANGE] * 3
        assert_drawn_from(k_draws(env, 8), WIDE_RANGE, DEFAULT_RANGE)
        with pytest.raises(ValueError):  # a list must have num_envs values
            env.set_attr("motor_constant_range", [WIDE_RANGE] * (N_ENVS + 1))
    reference.close()


def test_native_set_attr_per_env_values(native) -> None:
    """As SyncVectorEnv: a list of num_envs values sets env j's to values[j]."""
    fixed = (1.0, 1.0)
    native.set_attr("motor_constant_range", [DEFAULT_RANGE, fixed, DEFAULT_RANGE])
    assert [tuple(v) for v in native.get_attr("motor_constant_range")] == \
        [DEFAULT_RANGE, fixed, DEFAULT_RANGE]
    draws = k_draws(native, 4)
    np.testing.assert_array_equal(draws[:, 1], 1.0)
    assert np.all(draws[:, [0, 2]] != 1.0)


@pytest.mark.parametrize("mode", ["sync", "async"])
def test_set_attr_reaches_the_single_envs(mode) -> None:
    """Gymnasium's set_attr uses set_wrapper_attr: it must find the attribute on the single
    env (a tuple of 2 would be read as per-env values, so pass a list of num_envs)."""
    env = make_vector(mode)
    env.set_attr("motor_constant_range", [WIDE_RANGE] * N_ENVS)
    assert [tuple(v) for v in env.get_attr("motor_constant_range")] == [WIDE_RANGE] * 3
    assert_drawn_from(k_draws(env, 8), WIDE_RANGE, DEFAULT_RANGE)
    env.close()


# ------------------------------------------------------------------ TorchRL


def test_torchrl_single_env_specs_and_info_rollout() -> None:
    from torchrl.envs import GymEnv
    from torchrl.envs.utils import check_env_specs

    check_env_specs(GymEnv(ENV_ID))
    env = GymEnv(ENV_ID, max_episode_steps=MAX_STEPS, **SHORT).auto_register_info_dict()
    check_env_specs(env)
    rollout = env.rollout(50, break_when_any_done=False)
    keys = rollout.keys(include_nested=True)
    for key in ("cross_track_error", "heading_error", "motor_constants",
                "termination_reason"):
        assert ("next", key) in keys, sorted(map(str, keys))
    assert rollout["next", "done"].any(), "the rollout should cross an episode end"


def test_torchrl_gym_env_num_envs_specs_and_info_rollout() -> None:
    from torchrl.envs import GymEnv
    from torchrl.envs.utils import check_env_specs

    # ``import torchrl`` makes "spawn" the default start method, and GymEnv(num_envs=...)
    # builds an AsyncVectorEnv of gym.make(id): a spawned worker has not imported
    # diffdrive_gym, so the id must name its module for Gymnasium to import it.
    env = GymEnv(f"diffdrive_gym:{ENV_ID}", num_envs=4, max_episode_steps=MAX_STEPS, **SHORT)
    check_env_specs(env)
    rollout = env.rollout(50, break_when_any_done=False)
    assert rollout.batch_size == (4, 50)
    assert ("next", "cross_track_error") in rollout.keys(include_nested=True)
    assert rollout["next", "done"].any()
    env.close()


def test_torchrl_gym_wrapper_of_native_same_step() -> None:
    from torchrl.envs import GymWrapper
    from torchrl.envs.utils import check_env_specs

    native = make_vector(n_envs=4, autoreset_mode=AutoresetMode.SAME_STEP)
    env = GymWrapper(native)
    check_env_specs(env)
    rollout = env.rollout(50, break_when_any_done=False)
    assert rollout.batch_size == (4, 50)
    keys = rollout.keys(include_nested=True)
    assert ("next", "cross_track_error") in keys, sorted(map(str, keys))
    assert rollout["next", "done"].any()
    assert np.all(np.isfinite(rollout["next", "observation"].numpy()))
    env.close()


def test_torchrl_gym_wrapper_of_native_disabled() -> None:
    from torchrl.envs import GymWrapper
    from torchrl.envs.utils import check_env_specs

    env = GymWrapper(make_vector(n_envs=4, autoreset_mode=AutoresetMode.DISABLED))
    check_env_specs(env)
    rollout = env.rollout(50, break_when_any_done=False)  # partial resets via reset_mask
    assert rollout.batch_size == (4, 50)
    assert rollout["next", "done"].any()
    env.close()


# ------------------------------------------------------------------ stable-baselines3


def sb3_adapter(n_envs: int = N_ENVS, **kwargs):
    from diffdrive_gym.integrations.sb3 import DiffDriveVecEnv

    venv = DiffDriveVecEnv(n_envs, **{**SHORT, "max_episode_steps": MAX_STEPS, **kwargs})
    venv.seed(SEED)
    return venv


def run_sb3(venv, actions: np.ndarray) -> np.ndarray:
    return np.stack([venv.step(a)[0] for a in actions])


def test_sb3_env_method_with_indices_acts_on_those_envs_only() -> None:
    ours, reference = sb3_adapter(), sb3_adapter()
    np.testing.assert_array_equal(ours.reset(), reference.reset())
    actions = random_actions(10, N_ENVS)
    np.testing.assert_array_equal(run_sb3(ours, actions[:5]), run_sb3(reference, actions[:5]))
    results = ours.env_method("reset", indices=[0])
    assert len(results) == 1
    obs, ref = run_sb3(ours, actions[5:]), run_sb3(reference, actions[5:])
    np.testing.assert_array_equal(obs[:, 1:], ref[:, 1:], err_msg="envs 1, 2 were touched")
    assert not np.array_equal(obs[:, 0], ref[:, 0]), "env 0 was not reset"


def test_sb3_get_attr_and_set_attr_with_indices() -> None:
    venv = sb3_adapter()
    values = venv.get_attr("motor_constant_range", indices=[0, 2])
    assert len(values) == 2 and all(tuple(v) == DEFAULT_RANGE for v in values)
    fixed = (1.0, 1.0)
    venv.set_attr("motor_constant_range", fixed, indices=[1])
    assert [tuple(v) for v in venv.get_attr("motor_constant_range")] == \
        [DEFAULT_RANGE, fixed, DEFAULT_RANGE]
    # behaviour, not only the attribute: env 1 now runs with K1 = K2 = 1 (same start draws)
    all_fixed = sb3_adapter(motor_constant_range=fixed)
    actions = random_actions(8, N_ENVS)
    venv.seed(SEED)
    obs = np.concatenate([venv.reset()[None], run_sb3(venv, actions)])
    ref_fixed = np.concatenate([all_fixed.reset()[None], run_sb3(all_fixed, actions)])
    ref_default = sb3_adapter()
    ref = np.concatenate([ref_default.reset()[None], run_sb3(ref_default, actions)])
    np.testing.assert_array_equal(obs[:, 1], ref_fixed[:, 1])
    np.testing.assert_array_equal(obs[:, [0, 2]], ref[:, [0, 2]])


def test_sb3_make_vec_env_setting_reaches_the_envs() -> None:
    """SB3 2.x's DummyVecEnv.set_attr does a plain ``setattr`` on the outermost wrapper
    (Monitor), which no env can intercept (SB3 issue 1573); SB3's way to reach the env
    below the wrappers is ``env_method("set_wrapper_attr", ...)``, which needs the
    attribute on the single env."""
    from stable_baselines3.common.env_util import make_vec_env

    venv = make_vec_env(ENV_ID, n_envs=2, seed=0)
    venv.env_method("set_wrapper_attr", "motor_constant_range", WIDE_RANGE)
    assert [tuple(v) for v in venv.get_attr("motor_constant_range")] == [WIDE_RANGE] * 2
    draws = []
    for _ in range(8):
        venv.reset()
        draws.append([info["motor_constants"] for info in venv.reset_infos])
    assert_drawn_from(np.array(draws), WIDE_RANGE, DEFAULT_RANGE)
    venv.close()


# ------------------------------------------------------------------ reproducibility


def test_out_of_range_reset_option_raises_and_says_how_to_widen(single_env) -> None:
    with pytest.raises(ValueError) as error:
        single_env.reset(options={"motor_constants": (2.0, 2.0)})
    message = str(error.value)
    assert "range" in message and ("widen" in message or "wider" in message), message
    single_env.reset(seed=0)  # still usable
    native = make_vector()
    with pytest.raises(ValueError, match="range"):
        native.reset(options={"motor_constants": (2.0, 2.0)})
    native.close()


def single_episode(env, seed: int, actions: np.ndarray) -> list:
    out = [env.reset(seed=seed)]
    for a in actions:
        out.append(env.step(a))
        if out[-1][2] or out[-1][3]:
            break
    return out


def test_seeded_single_episode_is_independent_of_history(single_env) -> None:
    actions = random_actions(MAX_STEPS, 1, seed=3)[:, 0]
    fresh = gym.make(ENV_ID, max_episode_steps=MAX_STEPS, **SHORT)
    reference = single_episode(fresh, 42, actions)
    history = [
        {"motor_constants": (1.05, 0.95)},
        {"motor_constants": (0.5, 0.5)},  # outside the declared range: raises, no trace
        {"initial_pose": (3.0, 0.1, 0.2)},
        None,
        {"motor_constants": (2.0, 2.0)},
    ]
    for k, options in enumerate(history):
        try:
            single_env.reset(seed=k, options=options)
        except ValueError:
            continue
        for a in random_actions(7, 1, seed=k)[:, 0]:
            single_env.step(a)
    again = single_episode(single_env, 42, actions)
    assert len(again) == len(reference)
    for t, (ours, ref) in enumerate(zip(again, reference, strict=True)):
        for k, (a, b) in enumerate(zip(ours, ref, strict=True)):
            if isinstance(b, dict):
                assert set(a) == set(b), f"item {t}: info keys differ"
                for key in b:
                    assert np.asarray(a[key]).dtype == np.asarray(b[key]).dtype, key
                    np.testing.assert_array_equal(a[key], b[key], err_msg=f"{t}: {key}")
            else:
                np.testing.assert_array_equal(a, b, err_msg=f"item {t}, field {k}")
    fresh.close()


def test_seeded_vector_episode_is_independent_of_history(native) -> None:
    actions = random_actions(N_STEPS, N_ENVS, seed=4)
    fresh = make_vector()
    history = [
        [{"motor_constants": (1.05, 0.95)}, {}, {"initial_pose": (1.0, 0.2, 0.1)}],
        [{}, {"motor_constants": (0.5, 0.5)}, {}],  # outside: raises, no trace
        {"motor_constants": (2.0, 2.0)},
        None,
    ]
    for k, options in enumerate(history):
        try:
            native.reset(seed=k, options=options)
        except ValueError:
            continue
        for a in random_actions(9, N_ENVS, seed=k):
            native.step(a)
    for t, (ours, ref) in enumerate(zip(run_episode_ends(native, actions, AutoresetMode.NEXT_STEP),
                                        run_episode_ends(fresh, actions, AutoresetMode.NEXT_STEP),
                                        strict=True)):
        for k in range(4):
            np.testing.assert_array_equal(ours[k], ref[k], err_msg=f"item {t}, field {k}")
        assert_infos_equal(ours[4], ref[4], f"item {t} after history")
    fresh.close()


def test_other_rows_are_untouched_by_a_partial_reset() -> None:
    """DISABLED mode: resetting row 0 (with options) leaves rows 1, 2 bit for bit."""
    ours, ref = (make_vector(autoreset_mode=AutoresetMode.DISABLED, max_episode_steps=400,
                             max_cross_track=2.0, max_heading_error=1.5) for _ in range(2))
    for env in (ours, ref):
        env.reset(seed=SEED, options=STRAIGHT)
    forward = np.full((N_ENVS, 2), 0.6, dtype=np.float32)
    for t in range(30):
        if t == 10:
            ours.reset(options={"reset_mask": np.array([True, False, False]),
                                "motor_constants": (1.05, 0.95)})
        obs, reward, *_ = ours.step(forward)
        ref_obs, ref_reward, *_ = ref.step(forward)
        np.testing.assert_array_equal(obs[1:], ref_obs[1:], err_msg=f"step {t}")
        np.testing.assert_array_equal(reward[1:], ref_reward[1:], err_msg=f"step {t}")
    ours.close()
    ref.close()
