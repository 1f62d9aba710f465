"""scripts/export.py: the C99 model and controllers and the ONNX policy equal the Python ones.

The generated headers are compiled with the system C compiler (``cc``, strict C99, all
warnings as errors) into a shared library loaded with ctypes; a missing compiler fails
the tests (it never skips them).
"""

from __future__ import annotations

import ctypes
import shutil
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from policy_helpers import save_untrained

import diffdrive_gym
from agents import make_agent
from agents.export import FILES, export
from agents.export.onnx_policy import input_feed, policy_onnx
from agents.export.policy_weights import load_policy_weights
from agents.ppo import SHIPPED_ENV_ID, shipped_policy_files
from diffdrive_gym import RobotParams, simulate
from diffdrive_gym.export.model_header import model_header
from diffdrive_gym.simulation import core
from diffdrive_gym.simulation.layout import N_PARAMETERS, N_STATES, PARAMETER_NAMES, STATE_NAMES

REPO = Path(__file__).resolve().parents[1]
CFLAGS = ["-std=c99", "-O2", "-Wall", "-Wextra", "-Werror"]
SHIM = """\
#define DIFFDRIVE_API
#include "diffdrive_model.h"
{controllers}
void shim_rhs_batch(const double *s, const double *v, const double *p, int n, double *out)
{{
    int j;
    for (j = 0; j < n; ++j)
        diffdrive_rhs(s + DIFFDRIVE_N_STATES * j, v + 2 * j, p + DIFFDRIVE_N_PARAMS * j,
                      out + DIFFDRIVE_N_STATES * j);
}}
{ppo_batch}
"""
PPO_BATCH = """\
void shim_ppo_batch(const float *obs, int n, float *actions)
{
    int j;
    for (j = 0; j < n; ++j) diffdrive_ppo_act(obs + DIFFDRIVE_PPO_N_OBS * j, actions + 2 * j);
}
"""
F64 = np.ctypeslib.ndpointer(dtype=np.float64, flags="C_CONTIGUOUS")
F32 = np.ctypeslib.ndpointer(dtype=np.float32, flags="C_CONTIGUOUS")


def compiler() -> str:
    cc = shutil.which("cc")
    if cc is None:
        pytest.fail("no C compiler: tests/test_export.py needs `cc` (e.g. apt-get install gcc)")
    return cc


def build_library(directory: Path, name: str, controllers: bool) -> ctypes.CDLL:
    """Compile the headers in ``directory`` with external linkage into lib<name>.so."""
    source = directory / f"{name}.c"
    source.write_text(SHIM.format(
        controllers='#include "diffdrive_controllers.h"' if controllers else "",
        ppo_batch=PPO_BATCH if controllers else ""))
    library = directory / f"lib{name}.so"
    subprocess.run([compiler(), *CFLAGS, "-fPIC", "-shared", str(source), "-o", str(library),
                    "-lm"], check=True, capture_output=True, text=True)
    lib = ctypes.CDLL(str(library))
    lib.diffdrive_rhs.argtypes = [F64, F64, F64, F64]
    lib.diffdrive_rk4.argtypes = [F64, F64, F64, ctypes.c_double, ctypes.c_int]
    lib.diffdrive_stable_substeps.argtypes = [F64, ctypes.c_int, ctypes.c_double,
                                              ctypes.c_double]
    lib.diffdrive_stable_substeps.restype = ctypes.c_int
    lib.shim_rhs_batch.argtypes = [F64, F64, F64, ctypes.c_int, F64]
    if controllers:
        lib.shim_ppo_batch.argtypes = [F32, ctypes.c_int, F32]
        lib.diffdrive_ppo_act.argtypes = [F32, F32]
        lib.diffdrive_lqr_act.argtypes = [ctypes.c_void_p, F32, F32]
        lib.diffdrive_lqr_reset.argtypes = [ctypes.c_void_p]
        lib.diffdrive_line_observation.argtypes = [
            ctypes.c_double, ctypes.c_double, ctypes.c_double, ctypes.c_double, F64, F64, F64,
            ctypes.c_double, ctypes.c_double, ctypes.c_double, F32]
    return lib


class LQRState(ctypes.Structure):
    """``diffdrive_lqr_state``."""

    _fields_ = [("cross_track_integral", ctypes.c_double),
                ("speed_integral", ctypes.c_double), ("started", ctypes.c_int)]


@pytest.fixture(scope="module")
def exported(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("export") / "deploy"
    paths = export(out)
    assert [p.name for p in paths] == list(FILES) and all(p.is_file() for p in paths)
    return out


@pytest.fixture(scope="module")
def lib(exported: Path) -> ctypes.CDLL:
    return build_library(exported, "shim", controllers=True)


@pytest.fixture(scope="module")
def post_lib(tmp_path_factory) -> ctypes.CDLL:
    directory = tmp_path_factory.mktemp("post")
    (directory / "diffdrive_model.h").write_text(model_header("post"))
    return build_library(directory, "post", controllers=False)


def random_inputs(n: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """n random states, volts and robots (every parameter +-30 %, d in [-0.2, 0.2] m)."""
    rng = np.random.default_rng(seed)
    states = rng.uniform(-1.0, 1.0, (n, N_STATES)) * [5, 5, 4, 10, 10, 20, 20, 50, 50]
    volts = rng.uniform(-24.0, 24.0, (n, 2))
    params = np.tile(RobotParams().to_array(), (n, 1)) * rng.uniform(0.7, 1.3, (n, N_PARAMETERS))
    params[:, PARAMETER_NAMES.index("d")] = rng.uniform(-0.2, 0.2, n)
    return states, volts, np.ascontiguousarray(params)


# ----------------------------------------------------------------------------- the model


@pytest.mark.parametrize("hub_force", ["wheel", "post"])
def test_c_rhs_equals_numba_kernel(hub_force, lib, post_lib):
    states, volts, params = random_inputs(200, seed=1 if hub_force == "wheel" else 2)
    expected = np.empty_like(states)
    core.batch_kernels(hub_force).rhs_batch(states, volts, params, expected)
    got = np.empty_like(states)
    (lib if hub_force == "wheel" else post_lib).shim_rhs_batch(states, volts, params,
                                                                len(states), got)
    relative = np.abs(got - expected) / np.abs(expected)
    assert np.all(np.abs(params[:, PARAMETER_NAMES.index("d")]) > 0)
    assert relative.max() <= 1e-12, relative.max()


def test_c_rk4_equals_simulate_on_the_post_drift_run(post_lib):
    params = RobotParams(K2=0.99)
    traj = simulate((24.0, 24.0), 10.0, params=params, hub_force="post")
    h = float(traj.t[1] - traj.t[0])
    volts = np.array([24.0, 24.0])
    p = params.to_array()
    state = np.zeros(N_STATES)
    states = [state.copy()]
    for _ in range(len(traj.t) - 1):
        post_lib.diffdrive_rk4(state, volts, p, h, 1)
        states.append(state.copy())
    states = np.array(states)
    xy = [STATE_NAMES.index("x"), STATE_NAMES.index("y")]
    assert np.abs(states[:, xy] - traj.states[:, xy]).max() <= 1e-9
    assert traj["y"][-1] == pytest.approx(-2.44, abs=0.01)  # the post's drift
    whole = np.zeros(N_STATES)
    post_lib.diffdrive_rk4(whole, volts, p, h, len(traj.t) - 1)  # one call, same steps
    assert np.abs(whole[xy] - traj.states[-1, xy]).max() <= 1e-9


def test_c_stable_substeps_equals_core_rule(lib, post_lib):
    nominal = RobotParams().to_array()
    checked = 0
    for library, hub_force in ((lib, "wheel"), (post_lib, "post")):
        for k1, k2 in ((1.0, 1.0), (0.95, 1.05), (0.5, 2.0)):
            for scale_l, scale_r, d in ((1, 1, 0.0), (0.3, 1, 0.1), (10, 4, -0.1), (1, 0.2, 0.3)):
                row = nominal.copy()
                row[[9, 10]] = k1, k2
                row[8] *= scale_l
                row[7] *= scale_r
                row[6] = d
                for dt in (0.05, 0.01):
                    expected = core.stable_substeps(row[None], dt, 24.0, hub_force)
                    got = library.diffdrive_stable_substeps(row, 1, dt, 24.0)
                    assert got == expected, (hub_force, row, dt)
                    checked += 1
        corners = np.tile(nominal, (4, 1))
        corners[:, [9, 10]] = [(0.95, 0.95), (0.95, 1.05), (1.05, 0.95), (1.05, 1.05)]
        corners = np.ascontiguousarray(corners)
        assert library.diffdrive_stable_substeps(corners, 4, 0.05, 24.0) == \
            core.stable_substeps(corners, 0.05, 24.0, hub_force)
    assert checked == 48
    assert lib.diffdrive_stable_substeps(nominal, 0, 0.05, 24.0) == -1
    assert lib.diffdrive_stable_substeps(nominal, 1, -0.05, 24.0) == -1


def test_headers_are_header_only_c99(exported, tmp_path):
    """Both headers in two translation units of one program, -pedantic, no warning."""
    for name in ("a", "b"):
        (tmp_path / f"{name}.c").write_text(
            f'#include "diffdrive_model.h"\n#include "diffdrive_controllers.h"\n'
            f'int {name}(void);\nint {name}(void) {{ float o[DIFFDRIVE_N_OBS] = {{0}}, a[2];'
            f' diffdrive_ppo_state s; diffdrive_ppo_reset(&s); diffdrive_ppo_step(&s, o, a);'
            f' return (int)a[0]; }}\n')
    (tmp_path / "main.c").write_text("int a(void);\nint b(void);\n"
                                     "int main(void) { return a() + b(); }\n")
    subprocess.run([compiler(), *CFLAGS, "-pedantic", f"-I{exported}", "a.c", "b.c", "main.c",
                    "-lm", "-o", "two_units"], cwd=tmp_path, check=True, capture_output=True)
    text = (exported / "diffdrive_model.h").read_text()
    assert "RobotParams field order: Izz t_w m_w r m_b w d R L K1 K2" in text
    assert "#include <math.h>" in text and text.count("#include") == 1


# ------------------------------------------------------------------------ the controllers


def measured_observation(lib, state: np.ndarray, params: np.ndarray, info: dict,
                         previous_action: np.ndarray, integral: float) -> np.ndarray:
    """The C encoder's observation from the robot's measurements (SI units)."""
    r, w = params[PARAMETER_NAMES.index("r")], params[PARAMETER_NAMES.index("w")]
    rates = [STATE_NAMES.index("phi1_dot"), STATE_NAMES.index("phi2_dot")]
    currents = [STATE_NAMES.index("i1"), STATE_NAMES.index("i2")]
    yaw_rate = r / (2.0 * w) * (state[rates[0]] - state[rates[1]])
    obs = np.empty(12, dtype=np.float32)
    lib.diffdrive_line_observation(
        info["cross_track_error"], info["heading_error"], info["speed"], yaw_rate,
        np.ascontiguousarray(state[rates]), np.ascontiguousarray(state[currents]),
        np.ascontiguousarray(previous_action, dtype=np.float64), integral, 2.0, r, obs)
    return obs


def real_inputs(n_envs: int = 25, n_steps: int = 400, seed: int = 0
                ) -> tuple[np.ndarray, np.ndarray | None]:
    """(n_envs * n_steps, n_obs) inputs of the shipped policy's network in PPO-driven
    episodes (with exploration noise): the observations, then the LQR's commands (a
    residual policy) and the command history (if it has one) of the network's outputs;
    and the LQR's commands alone (n_envs * n_steps, 2), None for a plain policy."""
    from agents.residual import compose
    from diffdrive_gym.integrations.command_history import CommandBuffer
    from diffdrive_gym.tasks import DiffDriveLineVectorEnv

    weights = load_policy_weights(*shipped_policy_files(SHIPPED_ENV_ID))
    venv = DiffDriveLineVectorEnv(n_envs)
    obs, _ = venv.reset(seed=seed)
    lqr = make_agent("lqr", env=venv) if weights.residual_scale else None
    buffer = CommandBuffer(n_envs, weights.command_history or 1)
    rng = np.random.default_rng(seed)
    rows, base_rows = [], []
    for _ in range(n_steps):
        inputs = obs.copy()
        if lqr is not None:
            base = lqr.act(obs)
            base_rows.append(base)
            inputs = np.concatenate([inputs, base], axis=1)
        inputs = buffer.extend(inputs) if weights.command_history else inputs
        rows.append(inputs)
        outputs = weights.act(inputs) + rng.normal(0.0, 0.15, (n_envs, 2)).astype(np.float32)
        outputs = np.clip(outputs, -1, 1).astype(np.float32)
        buffer.push(outputs)
        actions = compose(base, outputs, weights.residual_scale) if lqr is not None else outputs
        obs, *_ = venv.step(actions)  # n_steps = the time limit: one episode per env
    venv.close()
    return (np.ascontiguousarray(np.concatenate(rows), dtype=np.float32),
            np.concatenate(base_rows) if lqr is not None else None)


def test_c_observation_encoder_is_the_envs_bit_for_bit(lib):
    """The measurements are the env's state (wheel rates, currents), its info (errors) and
    what the robot keeps itself (last action, the clipped integral of e dt)."""
    env = gym.make(diffdrive_gym.ENV_ID)  # v_ref 2 m/s, control_dt 0.05 s
    batch = env.unwrapped.batch  # the simulated robot's true state (n = 1)
    rng = np.random.default_rng(3)
    compared = 0
    for episode in range(3):
        obs, info = env.reset(seed=episode)
        previous, integral = np.zeros(2), 0.0
        for _ in range(150):
            encoded = measured_observation(lib, batch.states[0], batch.params[0], info,
                                           previous, integral)
            np.testing.assert_array_equal(encoded, obs)
            compared += 1
            action = rng.uniform(-1.2, 1.2, 2).astype(np.float32)  # some beyond the clip
            obs, _, terminated, _, info = env.step(action)
            previous = np.clip(action.astype(np.float64), -1.0, 1.0)
            integral = min(max(integral + info["cross_track_error"] * 0.05, -2.0), 2.0)
            if terminated:
                break
    assert compared > 100


def test_c_ppo_and_onnx_equal_the_agent_on_10000_real_observations(lib, exported):
    """The shipped policy's network (its inputs: observation [, LQR command] [, command
    history]) in C and ONNX against PPOAgent's own normalisation and SB3 policy call, and
    the C against the agent's compiled network exactly; for a residual policy ONNX also
    adds the scaled output to the LQR's command."""
    import onnxruntime as ort
    import torch

    from agents.residual import compose

    torch.set_num_threads(1)
    inputs, base = real_inputs()
    agent = make_agent("ppo", env=gym.make(SHIPPED_ENV_ID))  # what export.py exports
    n_older, n_base = 2 * agent.command_history, 2 if agent.residual else 0
    assert inputs.shape == (10_000, 12 + n_base + n_older)
    expected = np.clip(agent.model.predict(agent.normalize(inputs), deterministic=True)[0],
                       -1, 1)
    c_actions = np.empty((len(inputs), 2), dtype=np.float32)
    lib.shim_ppo_batch(inputs, len(inputs), c_actions)
    session = ort.InferenceSession(str(exported / "ppo_policy.onnx"),
                                   providers=["CPUExecutionProvider"])
    weights = load_policy_weights(*shipped_policy_files(SHIPPED_ENV_ID))
    (onnx_actions,) = session.run(["action"], input_feed(weights, inputs))
    assert onnx_actions.dtype == np.float32 and onnx_actions.shape == (10_000, 2)
    assert np.abs(c_actions - expected).max() <= 1e-5
    # The agent's compiled network (agents.network) sums each output in input order from
    # its bias, in float32, as the C does: the same actions bit for bit.
    np.testing.assert_array_equal(agent.network(inputs), c_actions)
    if n_base:
        expected = compose(base, expected, agent.residual["scale"])
    assert np.abs(onnx_actions - expected).max() <= 1e-5
    assert np.abs(expected).max() > 0.1  # not a trivial policy
    import onnx

    model = onnx.load(str(exported / "ppo_policy.onnx"))
    onnx.checker.check_model(model, full_check=True)
    assert [op.version for op in model.opset_import] == [17]
    names = [(i.name, i.type, i.shape[1]) for i in session.get_inputs()]
    assert names == [("obs", "tensor(float)", 12)] + (
        [("base_action", "tensor(float)", 2)] if n_base else []) + (
        [("older_actions", "tensor(float)", n_older)] if n_older else [])
    outputs = session.get_outputs()[0]
    assert (outputs.name, outputs.type, outputs.shape[1]) == ("action", "tensor(float)", 2)


def test_c_lqr_equals_the_python_agent_over_full_episodes(lib):
    env = gym.make(diffdrive_gym.ENV_ID)
    agent = make_agent("lqr")
    state = LQRState()
    action = np.empty(2, dtype=np.float32)
    largest, steps = 0.0, 0
    for seed in (0, 1):  # random starts: 0.5 m / 0.3 rad offsets exercise clip and windup
        obs, _ = env.reset(seed=seed)
        agent.reset()
        lib.diffdrive_lqr_reset(ctypes.byref(state))
        done = False
        while not done:
            expected = agent.act(obs)
            lib.diffdrive_lqr_act(ctypes.byref(state), np.ascontiguousarray(obs), action)
            largest = max(largest, float(np.abs(action - expected).max()))
            obs, _, terminated, truncated, _ = env.step(expected)
            done = terminated or truncated
            steps += 1
    assert steps == 800  # two full 400-step episodes
    assert largest <= 1e-9


def python_episode(agent_name: str, hub_force: str = "wheel",
                   may_end: bool = False) -> np.ndarray:
    """Cross-track error every second of example.c's episode, by the Python env and agent
    (NaN after the episode ends, as example.c prints it, if ``may_end``)."""
    env = gym.make(SHIPPED_ENV_ID, hub_force=hub_force)  # the line task's physics
    agent = make_agent(agent_name, env=env)  # PPO: the policy export.py exports; the LQR
    # it corrects, like the LQR agent, is designed for this env's hub-force law
    obs, info = env.reset(seed=0, options={"motor_constants": (1.0, 0.99),
                                           "initial_pose": (0.0, 0.0, 0.0)})
    agent.reset()
    errors = [info["cross_track_error"]]
    ended = False
    for step in range(1, 401):
        if not ended:
            obs, _, ended, _, info = env.step(agent.act(obs))
            assert may_end or not ended
        if step % 20 == 0:
            errors.append(np.nan if ended else info["cross_track_error"])
    return np.array(errors)


def run_example(directory: Path) -> tuple[np.ndarray, str]:
    """Build example.c warning-free and run it: its rows (t, e_ppo, e_lqr) and output."""
    build = subprocess.run([compiler(), *CFLAGS, "example.c", "-lm", "-o", "example"],
                           cwd=directory, capture_output=True, text=True)
    assert build.returncode == 0 and build.stderr == "", build.stderr
    run = subprocess.run([str(directory / "example")], capture_output=True, text=True,
                         check=True, timeout=30)
    rows = np.array([[float(v) for v in line.split()] for line in run.stdout.splitlines()
                     if not line.startswith("#")])
    assert rows.shape == (21, 3)
    np.testing.assert_allclose(rows[:, 0], np.arange(21.0))
    return rows, run.stdout


def test_example_builds_warning_free_and_matches_the_python_episode(exported):
    rows, output = run_example(exported)
    assert np.abs(rows[:, 1] - python_episode("ppo")).max() <= 1e-6
    assert np.abs(rows[:, 2] - python_episode("lqr")).max() <= 1e-6
    assert "17 RK4 substeps" in output  # the env's count (core.stable_substeps)


def test_post_law_export_matches_its_python_episode(tmp_path, post_lib):
    """--hub-force post: the model, the LQR design and example.c all follow the law."""
    export(tmp_path / "post", hub_force="post")
    rows, output = run_example(tmp_path / "post")
    assert "hub_force post" in output
    assert np.abs(rows[:, 2] - python_episode("lqr", "post")).max() <= 1e-6
    # The shipped policy was trained on the "wheel" law; under "post" (wheel-speed time
    # constants of 0.5 s and 1.4 s instead of 0.03 s) its closed loop can amplify the
    # float32 rounding differences between C and torch (<= 2e-7 per action): with the
    # current policy (a residual on the post-law LQR here) 1.6e-8 m at 1 s and 5.4e-8 m
    # over the 20 s; an earlier one, which wove off the line under this law, reached a
    # millimetre by 6 s. So the PPO column is compared tightly over the first second
    # (where the two laws' trajectories are centimetres apart) and loosely over 4 s, and
    # the LQR column, designed for the law, checks the export exactly.
    python = python_episode("ppo", "post", may_end=True)
    assert np.abs(rows[:2, 1] - python[:2]).max() <= 1e-6
    assert np.abs(rows[:5, 1] - python[:5]).max() <= 1e-4


def test_any_ppo_policy_file_relu_or_tanh(tmp_path):
    """A fresh PPO with other hidden sizes and ReLU: C and ONNX equal PPOAgent."""
    import onnxruntime as ort
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    from agents.export.controllers_header import ppo_source
    from agents.ppo import PPOAgent

    torch.set_num_threads(1)
    rng = np.random.default_rng(5)
    observations = rng.normal(0.0, 2.0, (500, 12)).astype(np.float32)
    for activation, net_arch in ((torch.nn.ReLU, [16, 8, 4]), (torch.nn.Tanh, [5])):
        venv = VecNormalize(DummyVecEnv([lambda: gym.make(diffdrive_gym.ENV_ID)]))
        venv.obs_rms.mean = rng.normal(0.0, 1.0, 12)
        venv.obs_rms.var = rng.uniform(0.1, 4.0, 12)
        model = PPO("MlpPolicy", venv, policy_kwargs={"net_arch": net_arch,
                                                      "activation_fn": activation}, seed=0)
        model.save(tmp_path / "model.zip")
        venv.save(tmp_path / "vecnormalize.pkl")
        agent = PPOAgent(model_path=tmp_path / "model.zip",
                         stats_path=tmp_path / "vecnormalize.pkl")
        expected = np.array([agent.act(o) for o in observations])
        weights = load_policy_weights(tmp_path / "model.zip")
        assert [layer.weight.shape[0] for layer in weights.hidden] == net_arch
        directory = tmp_path / activation.__name__
        directory.mkdir()
        (directory / "ppo.c").write_text(
            "#define DIFFDRIVE_API\n#include <math.h>\n" + ppo_source(weights) + "\n" + PPO_BATCH)
        subprocess.run([compiler(), *CFLAGS, "-fPIC", "-shared", "ppo.c", "-o", "libppo.so",
                        "-lm"], cwd=directory, check=True, capture_output=True)
        ppo = ctypes.CDLL(str(directory / "libppo.so"))
        ppo.shim_ppo_batch.argtypes = [F32, ctypes.c_int, F32]
        c_actions = np.empty((len(observations), 2), dtype=np.float32)
        ppo.shim_ppo_batch(observations, len(observations), c_actions)
        session = ort.InferenceSession(policy_onnx(weights).SerializeToString(),
                                       providers=["CPUExecutionProvider"])
        (onnx_actions,) = session.run(["action"], {"obs": observations})
        assert np.abs(c_actions - expected).max() <= 1e-5, activation
        assert np.abs(onnx_actions - expected).max() <= 1e-5, activation
        assert np.abs(weights.act(observations) - expected).max() <= 1e-5


PPO_EPISODE = """\
void shim_ppo_episode(const float *obs, int n, float *actions)
{
    diffdrive_ppo_state state;
    int j;
    diffdrive_ppo_reset(&state);
    for (j = 0; j < n; ++j)
        diffdrive_ppo_step(&state, obs + DIFFDRIVE_PPO_N_ENV_OBS * j, actions + 2 * j);
}
"""


def c_episode(directory: Path, source: str, observations: np.ndarray) -> np.ndarray:
    """The actions (n, 2) of diffdrive_ppo_step over ``observations`` (n, 12) from a fresh
    diffdrive_ppo_reset, compiled from ``source`` (C defining the PPO controller)."""
    (directory / "ppo.c").write_text("#define DIFFDRIVE_API\n" + source + "\n" + PPO_EPISODE)
    subprocess.run([compiler(), *CFLAGS, "-fPIC", "-shared", "ppo.c", "-o", "libppo.so",
                    "-lm"], cwd=directory, check=True, capture_output=True)
    ppo = ctypes.CDLL(str(directory / "libppo.so"))
    ppo.shim_ppo_episode.argtypes = [F32, ctypes.c_int, F32]
    actions = np.empty((len(observations), 2), dtype=np.float32)
    ppo.shim_ppo_episode(np.ascontiguousarray(observations, dtype=np.float32),
                         len(observations), actions)
    return actions


def test_policy_with_a_command_history_in_c_and_onnx(tmp_path):
    """A policy trained with a command history of 3 (metadata beside the model): the C
    controller's diffdrive_ppo_step and the ONNX model's two inputs act as PPOAgent does
    over a closed-loop episode, the history included."""
    import onnxruntime as ort
    import torch
    from stable_baselines3.common.vec_env import VecNormalize

    from agents.export.controllers_header import ppo_source
    from agents.ppo import PPOAgent
    from diffdrive_gym.integrations.command_history import CommandBuffer
    from diffdrive_gym.integrations.sb3 import CommandHistory, DiffDriveVecEnv

    torch.set_num_threads(1)
    venv = VecNormalize(CommandHistory(DiffDriveVecEnv(1, env_id=SHIPPED_ENV_ID), 3))
    weights = save_untrained(tmp_path, venv, SHIPPED_ENV_ID, seed=8, action_std=0.5)
    assert (weights.command_history, weights.n_obs, weights.n_env_obs) == (3, 18, 12)

    env = gym.make(SHIPPED_ENV_ID)
    agent = PPOAgent(env, model_path=tmp_path / "model.zip")
    obs, _ = env.reset(seed=3)
    agent.reset()
    observations, expected = [], []
    for _ in range(200):
        observations.append(obs)
        expected.append(agent.act(obs))
        obs, *_ = env.step(expected[-1])
    observations, expected = np.array(observations, np.float32), np.array(expected)
    assert np.abs(np.diff(expected, axis=0)).max() > 0.01  # the history inputs vary

    c_actions = c_episode(tmp_path, "#include <math.h>\n" + ppo_source(weights), observations)
    assert np.abs(c_actions - expected).max() <= 1e-5

    buffer, older = CommandBuffer(1, 3), []
    for action in expected:  # what the caller feeds the ONNX model: its own commands
        older.append(buffer.older()[0])
        buffer.push(action[None])
    session = ort.InferenceSession(policy_onnx(weights).SerializeToString(),
                                   providers=["CPUExecutionProvider"])
    assert [i.name for i in session.get_inputs()] == ["obs", "older_actions"]
    (onnx_actions,) = session.run(["action"], {"obs": observations,
                                               "older_actions": np.array(older)})
    assert np.abs(onnx_actions - expected).max() <= 1e-5


def test_residual_policy_in_c_and_onnx(tmp_path):
    """A policy that corrects the LQR (scale 0.5, a command history of 2): the C
    controller's diffdrive_ppo_step (its LQR inside) and the ONNX model fed the LQR's
    command act as PPOAgent does over a closed-loop episode."""
    import onnxruntime as ort
    import torch
    from stable_baselines3.common.vec_env import VecNormalize

    from agents.export.controllers_header import controllers_header
    from agents.ppo import PPOAgent
    from agents.residual_wrapper import LQRResidual
    from diffdrive_gym.integrations.sb3 import CommandHistory, DiffDriveVecEnv

    torch.set_num_threads(1)
    venv = VecNormalize(CommandHistory(LQRResidual(
        DiffDriveVecEnv(1, env_id=SHIPPED_ENV_ID), scale=0.5), 2))
    weights = save_untrained(tmp_path, venv, SHIPPED_ENV_ID, seed=9, action_std=0.3)
    assert (weights.residual_scale, weights.command_history, weights.n_obs,
            weights.n_env_obs) == (0.5, 2, 18, 12)

    env = gym.make(SHIPPED_ENV_ID)
    agent = PPOAgent(env, model_path=tmp_path / "model.zip")
    lqr = make_agent("lqr", env=env)
    obs, _ = env.reset(seed=4)
    agent.reset()
    lqr.reset()
    observations, inputs, expected, moved = [], [], [], 0
    for _ in range(200):
        observations.append(obs)
        expected.append(agent.act(obs))
        inputs.append(agent.last_input)
        moved += int(np.any(expected[-1] != lqr.act(obs)))  # the correction acts
        obs, *_ = env.step(expected[-1])
    observations, expected = np.array(observations, np.float32), np.array(expected)
    inputs = np.array(inputs, np.float32)
    assert moved > 100

    c_actions = c_episode(tmp_path, controllers_header(weights), observations)
    assert np.abs(c_actions - expected).max() <= 1e-5

    session = ort.InferenceSession(policy_onnx(weights).SerializeToString(),
                                   providers=["CPUExecutionProvider"])
    assert [i.name for i in session.get_inputs()] == ["obs", "base_action", "older_actions"]
    (onnx_actions,) = session.run(["action"], input_feed(weights, inputs))
    assert np.abs(onnx_actions - expected).max() <= 1e-5


# ------------------------------------------------------------------------------ bad input


def run_script(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(REPO / "scripts" / "export.py"), *args],
                          capture_output=True, text=True, cwd=REPO, timeout=120)


def test_bad_input_is_refused_and_nothing_half_written(tmp_path, capsys):
    from stable_baselines3 import A2C

    out = tmp_path / "deploy"
    out.mkdir()
    (out / "keep.txt").write_text("mine")
    a2c = tmp_path / "a2c.zip"
    A2C("MlpPolicy", gym.make(diffdrive_gym.ENV_ID), seed=0).save(a2c)
    (tmp_path / "a2c_vecnormalize.pkl").write_bytes(b"")
    not_zip = tmp_path / "policy.zip"
    not_zip.write_text("not a model")
    a_file = tmp_path / "a_file"
    a_file.write_text("x")

    result = run_script("--out", str(out), "--hub-force", "magic")
    assert result.returncode == 2 and "--hub-force" in result.stderr
    sys.path.insert(0, str(REPO / "scripts"))
    try:
        import export as script
    finally:
        sys.path.remove(str(REPO / "scripts"))
    cases = {
        "is not a file": ["--out", str(out), "--policy", str(tmp_path / "missing.zip")],
        "not a PPO model": ["--out", str(out), "--policy", str(a2c)],
        "not a stable-baselines3 model": ["--out", str(out), "--policy", str(not_zip)],
        "is not a directory": ["--out", str(a_file)],
    }
    for message, argv in cases.items():
        assert script.main(argv) == 2, message
        assert message in capsys.readouterr().err
    with pytest.raises(ValueError, match="--policy"):
        export(out, policy=a2c)
    with pytest.raises(ValueError, match="--hub-force"):
        export(out, hub_force="magic")
    with pytest.raises(ValueError, match="--out"):
        export(a_file)
    assert sorted(p.name for p in out.iterdir()) == ["keep.txt"]
    assert a_file.read_text() == "x"
    assert not [p for p in tmp_path.iterdir() if ".export-" in p.name]  # no staging left
