"""The env's public contract: checkers, registration, spaces, info, and bad inputs.

- Gymnasium's and stable-baselines3's env checkers pass with every warning an error.
- ``DiffDriveLine-v0`` is made from a clean interpreter (``python -c``) by id, by
  ``"module:id"`` and by ``gym.make_vec`` (the native vector env, not SyncVectorEnv);
  both truncate after the registration's 400 steps.
- Every bad action, reset option and constructor argument raises ValueError naming the
  field, and the env is unchanged by the failed call: its next step equals the step of
  a twin env that never saw the bad input.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
import textwrap
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import diffdrive_gym
from diffdrive_gym import simulate
from diffdrive_gym.registration import ENVS
from diffdrive_gym.tasks import DiffDriveLineEnv, DiffDriveLineVectorEnv
from diffdrive_gym.tasks.line.task import OBSERVATION_NAMES

ENV_ID = "DiffDriveLine-v0"
INFO_KEYS = {"pose", "cross_track_error", "heading_error", "motor_constants", "speed"}
STRAIGHT = {"motor_constants": (1.0, 1.0), "initial_pose": (0.0, 0.0, 0.0)}


# ----------------------------------------------------------------------------- checkers


@pytest.mark.parametrize("make", [
    pytest.param(lambda: DiffDriveLineEnv(), id="class"),
    pytest.param(lambda: DiffDriveLineEnv(params={"d": 0.1}, hub_force="post"), id="d_seed"),
    *(pytest.param(lambda env_id=env_id: gym.make(env_id).unwrapped, id=env_id)
      for env_id in ENVS),
])
def test_gymnasium_env_checker_passes_without_warnings(make) -> None:
    """Every registered id. (gym.make itself notes, as a DeprecationWarning, that a v0 id
    has a newer version; that is Gymnasium's notice, not the checker's, so the env is made
    before warnings become errors.)"""
    env = make()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        gym_check_env(env, skip_render_check=True)
    env.close()


@pytest.mark.parametrize("make", [
    pytest.param(lambda: DiffDriveLineEnv(), id="class"),
    *(pytest.param(lambda env_id=env_id: gym.make(env_id).unwrapped, id=env_id)
      for env_id in ENVS),
])
def test_sb3_env_checker_passes_without_warnings(make) -> None:
    env = make()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sb3_check_env(env, warn=True, skip_render_check=True)
    env.close()


# ----------------------------------------------------------------- registration, clean


def run_clean(code: str) -> dict:
    """Run ``code`` in a fresh interpreter; it prints one JSON object, returned here."""
    result = subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True,
        timeout=120, check=False,
    )
    assert result.returncode == 0, result.stderr
    return json.loads(result.stdout.strip().splitlines()[-1])


TRUNCATION_PROBE = """
    import json
    import numpy as np
    import gymnasium as gym
    {imports}

    def single_truncation_step(env):
        env.reset(seed=0, options={straight})
        for k in range(1, 1000):
            _, _, terminated, truncated, _ = env.step(np.array([0.4, 0.4], np.float32))
            if terminated or truncated:
                return k, bool(terminated), bool(truncated)

    def vector_truncation_step(venv):
        venv.reset(seed=0, options={straight})
        for k in range(1, 1000):
            _, _, terminated, truncated, _ = venv.step(np.full((venv.num_envs, 2), 0.4, np.float32))
            if terminated.any() or truncated.any():
                return k, terminated.tolist(), truncated.tolist()

    env = gym.make("{env_id}")
    venv = gym.make_vec("{env_id}", num_envs=8)
    print(json.dumps({{
        "single_type": type(env.unwrapped).__name__,
        "single_spec_steps": env.spec.max_episode_steps,
        "single_entry_point": env.spec.entry_point,
        "vector_entry_point": env.spec.vector_entry_point,
        "single_end": single_truncation_step(env),
        "vector_type": type(venv).__name__,
        "vector_module": type(venv).__module__,
        "vector_spec_steps": venv.spec.max_episode_steps,
        "vector_num_envs": venv.num_envs,
        "vector_autoreset": str(venv.metadata["autoreset_mode"].value),
        "vector_end": vector_truncation_step(venv),
    }}))
"""


@pytest.mark.parametrize("env_id, imports", [
    pytest.param(ENV_ID, "import diffdrive_gym", id="import_then_id"),
    pytest.param(f"diffdrive_gym:{ENV_ID}", "", id="module_colon_id"),
])
def test_make_and_make_vec_from_a_clean_process(env_id: str, imports: str) -> None:
    """By id after ``import diffdrive_gym`` and by ``"diffdrive_gym:id"`` with no import."""
    out = run_clean(TRUNCATION_PROBE.format(imports=imports, env_id=env_id,
                                            straight=repr(STRAIGHT)))
    assert out["single_type"] == "DiffDriveLineEnv"
    assert out["single_spec_steps"] == 400
    assert out["single_entry_point"] == "diffdrive_gym.tasks.line.env:DiffDriveLineEnv"
    assert out["vector_entry_point"] == "diffdrive_gym.tasks.line.env:DiffDriveLineVectorEnv"
    assert out["single_end"] == [400, False, True]
    assert out["vector_type"] == "DiffDriveLineVectorEnv"  # native, not SyncVectorEnv
    assert out["vector_module"].startswith("diffdrive_gym.")
    assert out["vector_spec_steps"] == 400
    assert out["vector_num_envs"] == 8
    assert out["vector_autoreset"] == "NextStep"
    assert out["vector_end"] == [400, [False] * 8, [True] * 8]


def test_registration_is_idempotent() -> None:
    spec = gym.spec(ENV_ID)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        diffdrive_gym.register()
    assert gym.spec(ENV_ID) is spec
    assert spec.max_episode_steps == 400


def test_the_older_seed_spelling_of_the_post_law_still_works_with_a_warning() -> None:
    """``hub_force="seed"`` was the post's law before it was named ``"post"``: the env,
    ``simulate`` and the agents take it, warn, and run exactly the post's law."""
    from agents import make_agent

    with pytest.warns(DeprecationWarning, match="hub_force='seed' is deprecated"):
        env = gym.make(ENV_ID, hub_force="seed")
    assert env.unwrapped.hub_force == "post"
    with pytest.warns(DeprecationWarning):
        old = simulate((24.0, 20.0), 1.0, hub_force="seed")
    new = simulate((24.0, 20.0), 1.0, hub_force="post")
    assert old.hub_force == "post" and np.array_equal(old.states, new.states)
    with pytest.warns(DeprecationWarning):
        assert make_agent("lqr", hub_force="seed").settings.hub_force == "post"


def test_make_kwargs_reach_the_env() -> None:
    env = gym.make(ENV_ID, params={"K1": 1.0, "d": 0.05}, v_ref=1.5, hub_force="post",
                   max_episode_steps=7)
    assert env.unwrapped.task.v_ref == 1.5
    assert env.unwrapped.batch.params_nominal.d == 0.05
    assert env.unwrapped.batch.hub_force == "post"
    env.reset(seed=0, options=STRAIGHT)
    ends = [env.step(np.zeros(2, np.float32))[3] for _ in range(7)]
    assert ends == [False] * 6 + [True]
    venv = gym.make_vec(ENV_ID, num_envs=3, v_ref=1.5, max_episode_steps=7)
    assert isinstance(venv, DiffDriveLineVectorEnv)
    assert venv.task.v_ref == 1.5 and venv.max_episode_steps == 7


# ------------------------------------------------------------------ spaces and info


def test_spaces_and_metadata() -> None:
    env = DiffDriveLineEnv()
    assert env.action_space == gym.spaces.Box(-1.0, 1.0, (2,), np.float32)
    space = env.observation_space
    assert space.dtype == np.float32 and space.shape == (len(OBSERVATION_NAMES),)
    assert np.all(np.isfinite(space.low)) and np.all(np.isfinite(space.high))
    assert env.metadata["render_fps"] == pytest.approx(20.0)
    assert DiffDriveLineEnv(control_dt=0.02).metadata["render_fps"] == pytest.approx(50.0)
    assert set(env.metadata["render_modes"]) == {"human", "rgb_array"}


def test_info_on_reset_and_step() -> None:
    env = DiffDriveLineEnv()
    options = {"motor_constants": (1.02, 0.97), "initial_pose": (1.0, 0.25, 0.1)}
    obs, info = env.reset(seed=0, options=options)
    assert INFO_KEYS <= set(info)
    np.testing.assert_array_equal(info["pose"], options["initial_pose"])
    np.testing.assert_array_equal(info["motor_constants"], options["motor_constants"])
    assert info["cross_track_error"] == pytest.approx(0.25)
    assert info["heading_error"] == pytest.approx(0.1)
    assert info["speed"] == 0.0
    assert obs.dtype == np.float32 and obs in env.observation_space
    obs, reward, terminated, truncated, info = env.step(np.array([0.5, 0.5], np.float32))
    assert INFO_KEYS <= set(info)
    assert isinstance(reward, float) and 0.0 <= reward <= 1.0
    assert terminated is False and truncated is False
    assert info["speed"] > 0.0
    assert info["pose"][0] > 1.0  # drove forward along +x
    np.testing.assert_array_equal(info["motor_constants"], options["motor_constants"])


def test_default_start_is_randomised_within_the_documented_ranges() -> None:
    env = DiffDriveLineEnv()
    constants, offsets, headings = [], [], []
    for seed in range(40):
        obs, info = env.reset(seed=seed)
        constants.append(info["motor_constants"])
        offsets.append(info["cross_track_error"])
        headings.append(info["heading_error"])
        np.testing.assert_array_equal(obs[3:11], [-1, 0, 0, 0, 0, 0, 0, 0])  # at rest
    constants = np.array(constants)
    assert np.all((constants >= 0.95) & (constants <= 1.05))
    assert np.all(np.abs(offsets) <= 0.5) and np.all(np.abs(headings) <= 0.3)
    assert np.std(constants) > 0.01 and np.std(offsets) > 0.1 and np.std(headings) > 0.05
    assert not np.allclose(constants[:, 0], constants[:, 1])  # K1, K2 independent


def test_terminates_off_the_line_and_says_why() -> None:
    env = DiffDriveLineEnv()
    env.reset(seed=0, options={"motor_constants": (1.0, 1.0), "initial_pose": (0, 1.95, 0.3)})
    for _ in range(100):
        _, _, terminated, truncated, info = env.step(np.array([0.5, 0.5], np.float32))
        if terminated:
            break
    assert terminated and not truncated
    assert abs(info["cross_track_error"]) > 2.0
    assert env.termination_reasons[info["termination_reason"]] == "cross_track_error"


def test_terminates_on_a_large_heading_error() -> None:
    env = DiffDriveLineEnv()
    env.reset(seed=0, options=STRAIGHT)
    for _ in range(100):
        _, _, terminated, _, info = env.step(np.array([-0.6, 0.6], np.float32))  # spin left
        if terminated:
            break
    assert terminated and env.termination_reasons[info["termination_reason"]] == "heading_error"
    assert abs(info["heading_error"]) > math.pi / 2


# ------------------------------------------------------------------------ bad inputs


def snapshot(env: DiffDriveLineEnv) -> tuple[np.ndarray, ...]:
    batch = env.batch
    return (batch.states.copy(), batch.params.copy(), batch.memory.copy(), batch.obs.copy(),
            batch.quantities.copy(), batch.status.copy(), batch.reward.copy())


def twin_envs() -> tuple[DiffDriveLineEnv, DiffDriveLineEnv]:
    """Two envs in the same state, a few steps into an episode."""
    envs = (DiffDriveLineEnv(), DiffDriveLineEnv())
    for env in envs:
        env.reset(seed=5)
        for _ in range(3):
            env.step(np.array([0.6, 0.3], np.float32))
    return envs


def assert_same_step(env: DiffDriveLineEnv, twin: DiffDriveLineEnv) -> None:
    action = np.array([0.2, 0.7], np.float32)
    out, expected = env.step(action), twin.step(action)
    np.testing.assert_array_equal(out[0], expected[0])
    assert out[1:4] == expected[1:4]
    np.testing.assert_array_equal(out[4]["pose"], expected[4]["pose"])


BAD_ACTIONS = {
    "nan": np.array([np.nan, 0.0], np.float32),
    "inf": np.array([0.0, np.inf]),
    "-inf": [-np.inf, 0.5],
    "too_long": np.zeros(3, np.float32),
    "scalar": 0.5,
    "2d": np.zeros((1, 2), np.float32),
    "empty": [],
    "string": "forward",
    "strings": ["a", "b"],
    "none": None,
    "dict": {"left": 1.0},
}


@pytest.mark.parametrize("action", BAD_ACTIONS.values(), ids=BAD_ACTIONS.keys())
def test_bad_action_raises_and_leaves_the_env_unchanged(action) -> None:
    env, twin = twin_envs()
    before = snapshot(env)
    with pytest.raises(ValueError, match="action"):
        env.step(action)
    for a, b in zip(snapshot(env), before, strict=True):
        np.testing.assert_array_equal(a, b)
    assert_same_step(env, twin)


def test_bad_action_through_gym_make_keeps_the_time_limit_count() -> None:
    env, twin = gym.make(ENV_ID, max_episode_steps=5), gym.make(ENV_ID, max_episode_steps=5)
    for e in (env, twin):
        e.reset(seed=1, options=STRAIGHT)
        e.step(np.zeros(2, np.float32))
    with pytest.raises(ValueError, match="action"):
        env.step(np.array([np.nan, 0.0], np.float32))
    action = np.full(2, 0.3, np.float32)
    for _ in range(4):
        out, expected = env.step(action), twin.step(action)
        np.testing.assert_array_equal(out[0], expected[0])
        assert out[1:4] == expected[1:4]
    assert out[3] is True  # truncated at step 5: the failed call did not count


def test_out_of_range_actions_are_clipped() -> None:
    env, twin = twin_envs()
    big = env.step(np.array([5.0, -3.0], np.float32))
    clipped = twin.step(np.array([1.0, -1.0], np.float32))
    np.testing.assert_array_equal(big[0], clipped[0])
    assert big[1] == clipped[1]
    np.testing.assert_array_equal(big[0][9:11], [1.0, -1.0])  # previous (clipped) action


BAD_OPTIONS = {
    "unknown_key": ({"motor_constant": (1.0, 1.0)}, "motor_constant"),
    "not_a_dict": ([("initial_pose", (0, 0, 0))], "options"),
    "K_short": ({"motor_constants": (1.0,)}, "motor_constants"),
    "K_long": ({"motor_constants": (1.0, 1.0, 1.0)}, "motor_constants"),
    "K_zero": ({"motor_constants": (1.0, 0.0)}, "motor_constants"),
    "K_negative": ({"motor_constants": (-1.0, 1.0)}, "motor_constants"),
    "K_nan": ({"motor_constants": (np.nan, 1.0)}, "motor_constants"),
    "K_string": ({"motor_constants": "strong"}, "motor_constants"),
    "pose_short": ({"initial_pose": (0.0, 0.0)}, "initial_pose"),
    "pose_long": ({"initial_pose": (0.0, 0.0, 0.0, 0.0)}, "initial_pose"),
    "pose_nan": ({"initial_pose": (0.0, np.nan, 0.0)}, "initial_pose"),
    "pose_inf": ({"initial_pose": (np.inf, 0.0, 0.0)}, "initial_pose"),
    "pose_none": ({"initial_pose": None}, "initial_pose"),
}


@pytest.mark.parametrize("options, field", BAD_OPTIONS.values(), ids=BAD_OPTIONS.keys())
def test_bad_reset_options_raise_and_leave_the_env_unchanged(options, field: str) -> None:
    env, twin = twin_envs()
    before = snapshot(env)
    with pytest.raises(ValueError, match=field):
        env.reset(seed=3, options=options)
    for a, b in zip(snapshot(env), before, strict=True):
        np.testing.assert_array_equal(a, b)
    assert_same_step(env, twin)
    # the generator was not consumed either: the next reset equals the twin's
    obs, info = env.reset()
    expected, expected_info = twin.reset()
    np.testing.assert_array_equal(obs, expected)
    np.testing.assert_array_equal(info["motor_constants"], expected_info["motor_constants"])


BAD_KWARGS = {
    "param_negative": ({"params": {"r": -0.1}}, "RobotParams.r"),
    "param_zero_mass": ({"params": {"m_b": 0.0}}, "RobotParams.m_b"),
    "param_nan": ({"params": {"L": float("nan")}}, "RobotParams.L"),
    "param_string": ({"params": {"Izz": "heavy"}}, "RobotParams.Izz"),
    "param_inf_d": ({"params": {"d": float("inf")}}, "RobotParams.d"),
    "param_unknown": ({"params": {"radius": 0.1}}, "radius"),
    "params_type": ({"params": [0.15]}, "params"),
    "hub_force": ({"hub_force": "torque"}, "hub_force"),
    "hub_force_none": ({"hub_force": None}, "hub_force"),
    "render_mode": ({"render_mode": "ascii"}, "render_mode"),
    "control_dt_zero": ({"control_dt": 0.0}, "control_dt"),
    "control_dt_nan": ({"control_dt": float("nan")}, "control_dt"),
    "control_dt_string": ({"control_dt": "fast"}, "control_dt"),
    "v_max_negative": ({"v_max": -24.0}, "v_max"),
    "v_ref_zero": ({"v_ref": 0.0}, "v_ref"),
    "v_ref_inf": ({"v_ref": float("inf")}, "v_ref"),
    "K_range_reversed": ({"motor_constant_range": (1.05, 0.95)}, "motor_constant_range"),
    "K_range_negative": ({"motor_constant_range": (-1.0, 1.0)}, "motor_constant_range"),
    "K_range_length": ({"motor_constant_range": (0.9, 1.0, 1.1)}, "motor_constant_range"),
    "K_range_nan": ({"motor_constant_range": (0.9, float("nan"))}, "motor_constant_range"),
    "line_point": ({"line_point": (0.0, 0.0, 0.0)}, "line_point"),
    "line_heading_nan": ({"line_heading": float("nan")}, "line_heading"),
    "start_offset_negative": ({"start_offset": -0.1}, "start_offset"),
    "start_offset_too_big": ({"start_offset": 2.5}, "start_offset"),
    "max_cross_track_zero": ({"max_cross_track": 0.0}, "max_cross_track"),
    "start_heading_too_big": ({"start_heading": 2.0}, "start_heading"),
    # issue 18's fuzz gaps: each a ValueError naming the field and its allowed range
    "extra_observations_none": ({"extra_observations": None}, "extra_observations"),
    "extra_rewards_number": ({"extra_rewards": 3}, "extra_rewards"),
    "extra_terminations_none": ({"extra_terminations": None}, "extra_terminations"),
    "extra_rewards_string": ({"extra_rewards": "track"}, "extra_rewards"),
    "control_dt_huge": ({"control_dt": 1e4}, r"control_dt must be in \(0, 1\]"),
    "v_max_huge": ({"v_max": 1e308}, r"v_max must be in \(0, 1000\]"),
    "action_delay_huge": ({"action_delay": 10**30}, r"action_delay must be an integer in \[0, 1"),
    "action_delay_range_huge": ({"action_delay": (0, 10**30)}, r"action_delay"),
}


@pytest.mark.filterwarnings("ignore:.*render_mode='ascii'.*:UserWarning")  # gym.make's own
@pytest.mark.parametrize("kwargs, field", BAD_KWARGS.values(), ids=BAD_KWARGS.keys())
def test_bad_constructor_arguments_raise(kwargs: dict, field: str) -> None:
    with pytest.raises(ValueError, match=field):
        DiffDriveLineEnv(**kwargs)
    with pytest.raises(ValueError, match=field):
        DiffDriveLineVectorEnv(2, **kwargs)
    with pytest.raises(ValueError, match=field):
        gym.make(ENV_ID, **kwargs)


BAD_SEEDS = {"float": 1.5, "string": "3", "negative": -1, "bool": True,
             "float_in_list": [0, 1.5], "string_in_list": ["3", 4]}


@pytest.mark.parametrize("seed", BAD_SEEDS.values(), ids=BAD_SEEDS.keys())
def test_bad_seeds_raise_the_same_value_error_in_the_single_and_the_vector_env(seed) -> None:
    """The vector env once read 1.5 as 1 and "3" as 3 where the single env refused them."""
    venv = DiffDriveLineVectorEnv(2)
    with pytest.raises(ValueError, match=r"seed(\[\d\])? must be None or an integer >= 0"):
        venv.reset(seed=seed)
    if not isinstance(seed, list):
        with pytest.raises(ValueError, match="seed must be None or an integer >= 0"):
            gym.make(ENV_ID).reset(seed=seed)
    assert np.array_equal(venv.reset(seed=np.int64(3))[0], venv.reset(seed=3)[0])


@pytest.mark.parametrize("kwargs, field", [
    ({"num_envs": 0}, "num_envs"),
    ({"num_envs": -3}, "num_envs"),
    ({"num_envs": 2.5}, "num_envs"),
    ({"num_envs": True}, "num_envs"),
    ({"num_envs": "8"}, "num_envs"),
    ({"num_envs": 2, "max_episode_steps": 0}, "max_episode_steps"),
    ({"num_envs": 2, "max_episode_steps": 1.5}, "max_episode_steps"),
], ids=["zero", "negative", "float", "bool", "string", "steps_zero", "steps_float"])
def test_bad_vector_arguments_raise(kwargs: dict, field: str) -> None:
    with pytest.raises(ValueError, match=field):
        DiffDriveLineVectorEnv(**kwargs)
