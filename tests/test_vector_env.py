"""The native vector env: equal to N single envs, NEXT_STEP autoreset, seeding, settings.

Env i of ``DiffDriveLineVectorEnv`` reset with seed s must reproduce ``gym.make`` seeded
s + i bitwise, step for step, across episode ends. Two references are used:

- a hand-written NEXT_STEP loop over single envs (Gymnasium 1.x's documented semantics:
  the step after an episode ends returns the reset observation and info, reward 0,
  terminated = truncated = False, and ignores that env's action);
- Gymnasium's own ``SyncVectorEnv`` (``gym.make_vec(..., vectorization_mode="sync")``),
  its reference implementation of the same mode. (Gymnasium 1.4 has no checker for
  vector envs; its vector wrappers are exercised instead.)

Small limits (|e| < 0.4 m, |psi| < 0.8 rad, 40 steps) make episodes end often, by both
termination kinds and by truncation.
"""

from __future__ import annotations

import pickle
from collections import Counter

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

from diffdrive_gym.tasks import DiffDriveLineEnv, DiffDriveLineVectorEnv

ENV_ID = "DiffDriveLine-v0"
INFO_KEYS = ("pose", "cross_track_error", "heading_error", "motor_constants", "speed")
SHORT = dict(max_cross_track=0.4, start_offset=0.3, max_heading_error=0.8, start_heading=0.3)
MAX_STEPS = 40
N_ENVS = 6
SEED = 11
N_STEPS = 300
STRAIGHT = {"motor_constants": (1.0, 1.0), "initial_pose": (0.0, 0.0, 0.0)}


def random_actions(n_steps: int, n_envs: int, seed: int = 0) -> np.ndarray:
    """(n_steps, n_envs, 2) float32 in [-1, 1]: even envs wander (heading terminations),
    odd envs drive forward with noise (cross-track terminations and truncations)."""
    rng = np.random.default_rng(seed)
    noise = rng.uniform(-1.0, 1.0, (n_steps, n_envs, 2))
    forward = np.clip(0.5 + 0.6 * noise, -1.0, 1.0)
    actions = np.where((np.arange(n_envs) % 2 == 0)[None, :, None], noise, forward)
    return actions.astype(np.float32)


def make_vector(n_envs: int = N_ENVS, **kwargs) -> DiffDriveLineVectorEnv:
    return gym.make_vec(ENV_ID, num_envs=n_envs, max_episode_steps=MAX_STEPS,
                        **{**SHORT, **kwargs})


def next_step_reference(actions: np.ndarray, seed: int):
    """Yield (obs, reward, terminated, truncated, infos) per step from single envs run
    by hand in NEXT_STEP mode; the first item is the reset's (obs, infos)."""
    n_envs = actions.shape[1]
    envs = [gym.make(ENV_ID, max_episode_steps=MAX_STEPS, **SHORT) for _ in range(n_envs)]
    resets = [env.reset(seed=seed + i) for i, env in enumerate(envs)]
    yield np.stack([o for o, _ in resets]), stack_infos([info for _, info in resets])
    done = [False] * n_envs
    for step_actions in actions:
        rows = []
        for i, env in enumerate(envs):
            if done[i]:
                obs, info = env.reset()
                rows.append((obs, 0.0, False, False, info))
            else:
                rows.append(env.step(step_actions[i]))
            done[i] = rows[-1][2] or rows[-1][3]
        obs, reward, terminated, truncated, infos = zip(*rows, strict=True)
        yield (np.stack(obs), np.array(reward), np.array(terminated), np.array(truncated),
               stack_infos(infos))


def stack_infos(infos) -> dict[str, np.ndarray]:
    return {key: np.stack([np.asarray(info[key]) for info in infos]) for key in INFO_KEYS}


def assert_infos_equal(infos: dict, expected: dict) -> None:
    for key in INFO_KEYS:
        np.testing.assert_array_equal(np.asarray(infos[key]), expected[key], err_msg=key)


# ------------------------------------------------------------------ type, metadata


def test_make_vec_gives_the_native_vector_env() -> None:
    venv = gym.make_vec(ENV_ID, num_envs=8)
    assert type(venv) is DiffDriveLineVectorEnv
    assert venv.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    assert venv.num_envs == 8 and venv.max_episode_steps == 400
    assert venv.single_action_space == DiffDriveLineEnv().action_space
    assert venv.single_observation_space == DiffDriveLineEnv().observation_space
    assert venv.action_space.shape == (8, 2) and venv.observation_space.shape == (8, 12)
    obs, infos = venv.reset(seed=0)
    assert obs.dtype == np.float32 and obs in venv.observation_space
    assert set(INFO_KEYS) <= set(infos)
    assert all(np.asarray(infos[key]).shape[0] == 8 for key in INFO_KEYS)
    obs, reward, terminated, truncated, infos = venv.step(venv.action_space.sample())
    assert obs in venv.observation_space
    assert reward.shape == terminated.shape == truncated.shape == (8,)
    assert terminated.dtype == truncated.dtype == np.bool_


def test_vector_infos_have_the_single_env_keys() -> None:
    """The vector env's docstring promises the single env's info keys."""
    _, single_info = DiffDriveLineEnv().reset(seed=0)
    _, vector_infos = DiffDriveLineVectorEnv(2).reset(seed=0)
    assert set(vector_infos) >= set(single_info)


# ---------------------------------------------------------- agreement with single envs


def test_vector_env_equals_single_envs_step_for_step_across_episode_ends() -> None:
    actions = random_actions(N_STEPS, N_ENVS)
    venv = make_vector()
    reference = next_step_reference(actions, SEED)
    obs, infos = venv.reset(seed=SEED)
    expected_obs, expected_infos = next(reference)
    np.testing.assert_array_equal(obs, expected_obs)
    assert_infos_equal(infos, expected_infos)
    ends: Counter[str] = Counter()
    for t, expected in enumerate(reference):
        obs, reward, terminated, truncated, infos = venv.step(actions[t])
        np.testing.assert_array_equal(obs, expected[0], err_msg=f"step {t}")
        np.testing.assert_array_equal(reward, expected[1], err_msg=f"step {t}")
        np.testing.assert_array_equal(terminated, expected[2], err_msg=f"step {t}")
        np.testing.assert_array_equal(truncated, expected[3], err_msg=f"step {t}")
        assert_infos_equal(infos, expected[4])
        errors = np.abs(infos["cross_track_error"][terminated])
        ends["cross_track"] += int(np.sum(errors > SHORT["max_cross_track"]))
        ends["heading"] += int(np.sum(np.abs(infos["heading_error"][terminated])
                                      > SHORT["max_heading_error"]))
        ends["truncated"] += int(truncated.sum())
    # the comparison covered every kind of episode end, many times
    assert min(ends.values()) >= 5, ends


def test_vector_env_equals_gymnasium_sync_vector_env() -> None:
    actions = random_actions(N_STEPS, N_ENVS, seed=1)
    native = make_vector()
    sync = gym.make_vec(ENV_ID, num_envs=N_ENVS, vectorization_mode="sync",
                        max_episode_steps=MAX_STEPS, **SHORT)
    assert isinstance(sync, gym.vector.SyncVectorEnv)
    assert sync.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    obs, infos = native.reset(seed=SEED)
    expected_obs, expected_infos = sync.reset(seed=SEED)
    np.testing.assert_array_equal(obs, expected_obs)
    assert_infos_equal(infos, expected_infos)
    n_ends = 0
    for t in range(N_STEPS):
        out, expected = native.step(actions[t]), sync.step(actions[t])
        for a, b in zip(out[:4], expected[:4], strict=True):
            np.testing.assert_array_equal(a, b, err_msg=f"step {t}")
        assert_infos_equal(out[4], expected[4])
        n_ends += int(np.sum(out[2] | out[3]))
    assert n_ends >= 20


# ---------------------------------------------------------------------- autoreset


def run_until_an_episode_ends(venv: DiffDriveLineVectorEnv, actions: np.ndarray) -> int:
    for t, step_actions in enumerate(actions):
        _, _, terminated, truncated, _ = venv.step(step_actions)
        if np.any(terminated | truncated):
            return t
    raise AssertionError("no episode ended")


def test_autoreset_step_returns_the_reset_and_ignores_the_action() -> None:
    actions = random_actions(200, N_ENVS, seed=2)
    venv_a, venv_b = make_vector(), make_vector()
    for venv in (venv_a, venv_b):
        venv.reset(seed=SEED)
        t = run_until_an_episode_ends(venv, actions)
    _, _, terminated, truncated, _ = venv_a.step(actions[t])  # a step past the end: ignored
    _, _, _, _, _ = venv_b.step(actions[t])
    ended = terminated | truncated
    # envs that just ended get opposite actions in the two copies; the others the same
    push = actions[t + 1].copy()
    pull = push.copy()
    pull[ended] = -push[ended]
    out_a, out_b = venv_a.step(push), venv_b.step(pull)
    for a, b in zip(out_a[:4], out_b[:4], strict=True):
        np.testing.assert_array_equal(a, b)
    obs, reward, terminated, truncated, infos = out_a
    assert np.all(reward[ended] == 0.0)
    assert not np.any(terminated[ended] | truncated[ended])
    # the returned observation is a new episode's start: at rest, zero memory
    np.testing.assert_array_equal(obs[ended][:, 3:], np.tile([-1] + [0] * 8, (ended.sum(), 1)))
    assert np.all(np.abs(infos["cross_track_error"][ended]) <= SHORT["start_offset"])
    assert np.all(infos["speed"][ended] == 0.0)
    # and the two copies stay equal afterwards
    for step_actions in actions[t + 2:t + 30]:
        out_a, out_b = venv_a.step(step_actions), venv_b.step(step_actions)
        for a, b in zip(out_a[:4], out_b[:4], strict=True):
            np.testing.assert_array_equal(a, b)


def test_envs_that_did_not_end_are_stepped_normally_at_the_autoreset_step() -> None:
    actions = random_actions(200, N_ENVS, seed=3)
    venv = make_vector()
    singles = [gym.make(ENV_ID, max_episode_steps=MAX_STEPS, **SHORT) for _ in range(N_ENVS)]
    venv.reset(seed=SEED)
    for i, env in enumerate(singles):
        env.reset(seed=SEED + i)
    for t in range(len(actions)):
        venv.step(actions[t])
        last = [env.step(actions[t, i]) for i, env in enumerate(singles)]
        ended = np.array([out[2] or out[3] for out in last])
        if ended.any():
            break
    running = np.flatnonzero(~ended)
    assert running.size > 0
    obs, reward, terminated, _, _ = venv.step(actions[t + 1])
    for i in running:
        expected = singles[i].step(actions[t + 1, i])
        np.testing.assert_array_equal(obs[i], expected[0])
        assert reward[i] == expected[1] > 0.0
        assert terminated[i] == expected[2]


def test_termination_on_the_time_limit_step_is_flagged_as_gym_make_does() -> None:
    """An episode that terminates on its last allowed step: gym.make's TimeLimit returns
    terminated = truncated = True; the vector env must return the same flags."""
    options = {"motor_constants": (1.0, 1.0), "initial_pose": (0.0, 0.2, 0.3)}
    forward = np.array([0.5, 0.5], np.float32)
    probe = DiffDriveLineEnv(**SHORT)
    probe.reset(seed=0, options=options)
    last_step = next(k for k in range(1, 200) if probe.step(forward)[2])
    single = gym.make(ENV_ID, max_episode_steps=last_step, **SHORT)
    venv = DiffDriveLineVectorEnv(2, max_episode_steps=last_step, **SHORT)
    single.reset(seed=0, options=options)
    venv.reset(seed=0, options=options)
    for _ in range(last_step):
        _, _, terminated, truncated, _ = single.step(forward)
        _, _, v_terminated, v_truncated, _ = venv.step(np.tile(forward, (2, 1)))
    assert terminated and truncated  # Gymnasium's TimeLimit sets both
    np.testing.assert_array_equal(v_terminated, [True, True])
    np.testing.assert_array_equal(v_truncated, [True, True])


def test_truncation_at_max_episode_steps() -> None:
    venv = DiffDriveLineVectorEnv(3, max_episode_steps=25)
    venv.reset(seed=0, options=STRAIGHT)
    forward = np.full((3, 2), 0.4, np.float32)
    for step in range(1, 25):
        _, _, terminated, truncated, _ = venv.step(forward)
        assert not np.any(terminated | truncated), step
    _, _, terminated, truncated, _ = venv.step(forward)
    assert np.all(truncated) and not np.any(terminated)
    _, reward, terminated, truncated, infos = venv.step(forward)  # the autoreset step
    assert np.all(reward == 0.0) and not np.any(terminated | truncated)
    # reset options held for that reset only: the new episodes are drawn at random
    assert np.all(np.abs(infos["motor_constants"] - 1.0) <= 0.05)
    assert not np.any(infos["motor_constants"] == 1.0)
    for step in range(1, 25):
        assert not np.any(venv.step(forward)[3]), step  # a full 25 steps again
    assert np.all(venv.step(forward)[3])


def test_reset_mid_episode_starts_every_env_afresh() -> None:
    actions = random_actions(60, N_ENVS, seed=4)
    venv = make_vector()
    venv.reset(seed=SEED)
    run_until_an_episode_ends(venv, actions)  # some envs now wait for their autoreset
    obs, _ = venv.reset(seed=SEED)
    expected, _ = make_vector().reset(seed=SEED)
    np.testing.assert_array_equal(obs, expected)
    _, reward, terminated, truncated, _ = venv.step(actions[0])
    assert np.all(reward > 0.0)  # no pending autoreset survived the reset
    assert not np.any(terminated | truncated)


# ------------------------------------------------------------------------- seeding


def test_seed_list_and_int_seed_agree() -> None:
    venv_int, venv_list = DiffDriveLineVectorEnv(4), DiffDriveLineVectorEnv(4)
    obs_int, info_int = venv_int.reset(seed=20)
    obs_list, info_list = venv_list.reset(seed=[20, 21, 22, 23])
    np.testing.assert_array_equal(obs_int, obs_list)
    np.testing.assert_array_equal(info_int["motor_constants"], info_list["motor_constants"])
    obs_perm, _ = DiffDriveLineVectorEnv(4).reset(seed=[23, 22, 21, 20])
    np.testing.assert_array_equal(obs_perm, obs_int[::-1])


def test_same_seed_same_batch_and_different_seed_different() -> None:
    a, _ = DiffDriveLineVectorEnv(4).reset(seed=3)
    b, _ = DiffDriveLineVectorEnv(4).reset(seed=3)
    c, _ = DiffDriveLineVectorEnv(4).reset(seed=4)
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(a[1:], c[:-1])  # env i + 1 of seed 3 is env i of seed 4
    assert not np.array_equal(a, c)


def test_unseeded_envs_differ() -> None:
    _, infos = DiffDriveLineVectorEnv(8).reset()
    constants = infos["motor_constants"]
    assert len({tuple(row) for row in constants}) == 8


@pytest.mark.parametrize("seed", [[1, 2, 3], [1, 2, 3, 4, 5], []], ids=["short", "long", "empty"])
def test_seed_list_of_wrong_length_raises(seed: list[int]) -> None:
    venv = DiffDriveLineVectorEnv(4)
    with pytest.raises(ValueError, match="seed"):
        venv.reset(seed=seed)


def test_bad_vector_actions_and_options_raise_and_change_nothing() -> None:
    venv, twin = DiffDriveLineVectorEnv(3), DiffDriveLineVectorEnv(3)
    for v in (venv, twin):
        v.reset(seed=0)
    bad_actions = [np.zeros((2, 2)), np.zeros(2), np.zeros((3, 3)),
                   np.array([[0, 0], [np.nan, 0], [0, 0]]), np.full((3, 2), np.inf), "go"]
    for action in bad_actions:
        with pytest.raises(ValueError, match="action"):
            venv.step(action)
    for options, field in [({"motor_constants": (1.0, -1.0)}, "motor_constants"),
                           ({"initial_pose": (0.0, 0.0)}, "initial_pose"),
                           ({"reset_mask": np.ones(2, bool)}, "reset_mask"),
                           ({"reset_mask": np.zeros(3, bool)}, "reset_mask")]:
        with pytest.raises(ValueError, match=field):
            venv.reset(options=options)
    actions = np.full((3, 2), 0.5, np.float32)
    for _ in range(3):
        out, expected = venv.step(actions), twin.step(actions)
        for a, b in zip(out[:4], expected[:4], strict=True):
            np.testing.assert_array_equal(a, b)


# ----------------------------------------------------------- restart, task settings


def test_restart_rows_draws_the_next_episode_of_those_envs() -> None:
    venv = DiffDriveLineVectorEnv(4)
    venv.reset(seed=30)
    for _ in range(10):
        venv.step(np.full((4, 2), 0.5, np.float32))
    moved = venv.batch.obs.copy()
    venv.restart(np.array([2]))
    single = DiffDriveLineEnv()
    single.reset(seed=32)
    expected, expected_info = single.reset()  # env 2's second episode
    np.testing.assert_array_equal(venv.batch.obs[2], expected)
    np.testing.assert_array_equal(venv.batch.params[2, 9:11], expected_info["motor_constants"])
    np.testing.assert_array_equal(venv.batch.obs[[0, 1, 3]], moved[[0, 1, 3]])


def test_motor_constant_range_applies_from_the_next_episodes() -> None:
    venv = DiffDriveLineVectorEnv(16, max_episode_steps=3, motor_constant_bounds=(0.7, 1.1))
    assert venv.motor_constant_range == (0.95, 1.05)
    _, infos = venv.reset(seed=0)
    substeps = venv.batch.n_substeps
    venv.motor_constant_range = (0.7, 0.8)
    assert venv.motor_constant_range == (0.7, 0.8)
    # the running episodes keep their constants ...
    for _ in range(3):
        _, _, _, truncated, step_infos = venv.step(np.zeros((16, 2), np.float32))
        np.testing.assert_array_equal(step_infos["motor_constants"], infos["motor_constants"])
    assert np.all(truncated)
    # ... and the next ones (autoreset and reset) draw from the new range
    _, _, _, _, step_infos = venv.step(np.zeros((16, 2), np.float32))
    for constants in (step_infos["motor_constants"], venv.reset()[1]["motor_constants"]):
        assert np.all((constants >= 0.7) & (constants <= 0.8))
    assert venv.batch.n_substeps == substeps  # fixed from motor_constant_bounds


def test_set_task_validates_and_keeps_the_old_task_on_error() -> None:
    venv = DiffDriveLineVectorEnv(2)
    task = venv.task
    for changes, field in [({"motor_constant_range": (1.1, 0.9)}, "motor_constant_range"),
                           ({"v_ref": -1.0}, "v_ref"), ({"control_dt": 0.1}, "control_dt"),
                           ({"v_max": 12.0}, "v_max"), ({"colour": "red"}, "colour")]:
        with pytest.raises(ValueError, match=field):
            venv.set_task(**changes)
        assert venv.task is task
    with pytest.raises(ValueError, match="motor_constant_range"):
        venv.motor_constant_range = (0.0, 1.0)
    assert venv.motor_constant_range == (0.95, 1.05)
    venv.set_task(v_ref=1.5, max_cross_track=1.0)
    assert venv.task.v_ref == 1.5 and venv.task.max_cross_track == 1.0


# ------------------------------------------------------------ wrappers, pickling


def test_gymnasium_vector_wrappers_accept_the_env() -> None:
    venv = gym.wrappers.vector.RecordEpisodeStatistics(make_vector())
    venv = gym.wrappers.vector.NormalizeObservation(venv)
    venv.reset(seed=SEED)
    actions = random_actions(120, N_ENVS, seed=5)
    lengths = []
    steps = np.zeros(N_ENVS, dtype=int)
    pending = np.zeros(N_ENVS, dtype=bool)
    for step_actions in actions:
        steps[~pending] += 1
        _, _, terminated, truncated, infos = venv.step(step_actions)
        done = terminated | truncated
        if "episode" in infos:
            lengths += list(infos["episode"]["l"][infos["_episode"]])
            np.testing.assert_array_equal(infos["episode"]["l"][done], steps[done])
        steps[pending] = 0
        pending = done
    assert len(lengths) >= 5
    assert max(lengths) <= MAX_STEPS


def test_pickled_vector_env_continues_identically() -> None:
    actions = random_actions(120, N_ENVS, seed=6)
    venv = make_vector()
    venv.reset(seed=SEED)
    for step_actions in actions[:37]:
        venv.step(step_actions)
    copy = pickle.loads(pickle.dumps(venv))
    for step_actions in actions[37:]:
        out, expected = copy.step(step_actions), venv.step(step_actions)
        for a, b in zip(out[:4], expected[:4], strict=True):
            np.testing.assert_array_equal(a, b)
        assert_infos_equal(out[4], expected[4])
