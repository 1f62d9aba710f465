"""The kernel translator (diffdrive_gym.export.kernel_js): every env's step translates, the
translation keeps Python's semantics where JavaScript's differ (run in headless Chromium
against the same kernels as plain Python), and anything outside the kernels' subset
fails loudly, naming the function and the line."""

from __future__ import annotations

import textwrap

import numpy as np
import pytest
from web_helpers import browser  # noqa: F401 (fixture)

from diffdrive_gym.export.javascript import core_kernels_js, model_js, task_kernels_js
from diffdrive_gym.export.kernel_js import TranslationError, parse_signature, translate_module
from diffdrive_gym.export.web import WEB_ENVS
from diffdrive_gym.simulation.core import kernels as core_kernels
from diffdrive_gym.simulation.layout import HUB_FORCE_LAWS


def test_every_page_env_and_the_core_translate():
    import gymnasium as gym

    for env_id in WEB_ENVS:
        task = gym.make(env_id).unwrapped.task
        module = task_kernels_js(task, "wheel")
        assert "step_batch" in set(module.entry_points)
        assert "function step_batch(" in module.source
        assert "BigInt.asUintN(64" in module.source  # the noise generator's uint64 wrap
    for law in HUB_FORCE_LAWS:
        core = core_kernels_js(law)
        assert {"rk4_trajectory", "rhs_jacobian"} <= set(core.entry_points)
        model = model_js(law)
        assert "function constants(p, c)" in model and "function rhs(s, v, c, out)" in model
        n_constants = core_kernels(law).N_CONSTANTS  # the numba module's, same pipeline
        assert f"const N_CONSTANTS = {n_constants};" in model


def test_signatures_give_array_types():
    types = parse_signature("int64(float64[:, ::1], uint64[::1], float32[:, ::1], int64, "
                            "boolean[::1])")
    assert [getattr(t, "ndim", 0) for t in types] == [2, 1, 2, 0, 1]
    assert [getattr(t, "dtype", getattr(t, "kind", None)) for t in types] == [
        "f64", "u64", "f32", "num", "bool"]


SEMANTICS = textwrap.dedent('''
    import math
    import numpy as np
    N = 3


    @kernel()
    def mix(z):
        z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
        return z + np.uint64(0x9E3779B97F4A7C15)


    @kernel("void(float64[::1], float64[:, ::1], uint64[::1], int64)")
    def probe(out, grid, state, k):
        out[0] = -7 % 3
        out[1] = 7.5 % -2.0
        out[2] = -7 // 2
        out[3] = int(-2.7)
        out[4] = math.floor(-2.5)
        a, b = 1.0, 2.0
        a, b = b, a
        out[5] = a - b
        total = 0.0
        for i in range(N, 0, -1):
            total = total * 10.0 + i
        out[6] = total
        grid[1] = grid[0]
        grid[2, :] = 4.0
        row = grid[0]
        out[7] = row[-1] + grid.shape[1]
        state[0] = mix(state[0])
        out[8] = float(state[0] >> np.uint64(11))
        out[9] = min(max(k, -1.0), 1.0) if k > 0 else abs(k)
        scratch = np.zeros(2)
        scratch[:] = 5.0
        out[10] = scratch[1]
        i = 0
        while True:
            i += 1
            if i > 4:
                break
        out[11] = i
''')


def test_translation_keeps_python_semantics(browser):  # noqa: F811
    namespace = {"kernel": lambda *a: (lambda f: f)}
    exec(SEMANTICS, namespace)
    out, grid = np.zeros(12), np.arange(9.0).reshape(3, 3)
    state = np.array([12345], dtype=np.uint64)
    with np.errstate(over="ignore"):  # uint64 wraps around, as numba's does
        namespace["probe"](out, grid, state, 3)
    module = translate_module(SEMANTICS)
    js = browser.execute_script(f"""
        const k = ({module.source})({{constants() {{}}, rhs() {{}}}});
        const out = new Float64Array(12), grid = k.__rows(Float64Array.from(
            [0, 1, 2, 3, 4, 5, 6, 7, 8]), 3, 3), state = new BigUint64Array([12345n]);
        k.probe(out, grid, state, 3);
        return [Array.from(out), Array.from(grid.data), state[0].toString()];""")
    np.testing.assert_array_equal(js[0], out)
    np.testing.assert_array_equal(js[1], grid.ravel())
    assert int(js[2]) == int(state[0])


@pytest.mark.parametrize("body, what", [
    ("    return [x for x in range(3)]\n", "ListComp"),
    ("    return np.sum(a)\n", "np.sum"),
    ("    return f(a=1)\n", "keyword"),
    ("    a.b = 1\n", "Attribute"),
    ("    for i in range(3):\n        pass\n    else:\n        pass\n", "for ... else"),
    ("    x = np.uint64(1)\n    return x + 1.5\n", "uint64"),
])
def test_unsupported_constructs_fail_loudly(body, what):
    text = (f'@kernel("void(float64[::1])")\ndef bad(a):\n{body}\n\n'
            "@kernel()\ndef f(a):\n    return a\n")
    with pytest.raises(TranslationError) as error:
        translate_module(text)
    assert "bad, line" in str(error.value) and what in str(error.value)


def test_bundle_sends_each_task_s_declared_settings_and_readout():
    """The bundle reads what a task declares, not the tracking tasks' fields by name: the
    parking task's goal distances and tolerances, its readout rows, its Dict layout."""
    import gymnasium as gym

    from diffdrive_gym.engine.settings import Items
    from diffdrive_gym.engine.task import resolved_check, setting_fields
    from diffdrive_gym.export.web import env_spec
    from diffdrive_gym.render.web import readout_rows
    from diffdrive_gym.tasks.parking.task import ParkingTask

    spec = env_spec("DiffDriveParking-v0", {})
    task = ParkingTask()
    declared = [f.name for f, s in setting_fields(ParkingTask)
                if not isinstance(resolved_check(ParkingTask, s), Items)]
    assert list(spec["task"]) == declared
    assert spec["task"]["goal_distance_range"] == [1.0, 4.0]
    assert spec["task"]["position_tolerance"] == task.position_tolerance
    assert "v_ref" not in spec["task"] and spec["geometries"] == {}
    assert spec["observation_groups"] == [
        [key, part.start, part.stop] for key, part in sorted(task.observation_groups().items())]
    assert spec["success_codes"] == [1]
    quantities = np.arange(1.0, len(task.QUANTITIES) + 1)
    shown = [r.value for r in task.readout(quantities)]
    rows = readout_rows(task)
    index = [q.name for q in task.QUANTITIES]
    assert [row["factor"] * quantities[index.index(row["quantity"])] for row in rows] == \
        pytest.approx(shown, rel=1e-15)
    assert [row["label"] for row in rows] == ["to goal", "heading", "speed"]
    line = env_spec("DiffDriveLine-v1", {})
    assert [row["quantity"] for row in line["readout"]] == ["cross_track_error", "speed"]
    assert line["observation_groups"] is None
    gym.make("DiffDriveLine-v1").close()


def test_a_readout_the_page_cannot_show_is_refused():
    from diffdrive_gym.engine.shapes import Reading
    from diffdrive_gym.engine.task import task_dataclass
    from diffdrive_gym.render.web import readout_rows
    from diffdrive_gym.tasks.parking.task import ParkingTask

    @task_dataclass
    class SquaredReadout(ParkingTask):
        def readout(self, quantities_row):
            return [Reading("squared", float(quantities_row[12]) ** 2)]

    with pytest.raises(ValueError, match="readout row 'squared' is not one quantity"):
        readout_rows(SquaredReadout())


def test_agents_bundle_holds_move_to_pose_for_parking_and_no_ppo_yet():
    import gymnasium as gym

    from agents import make_agent
    from agents.export.javascript import agents_bundle, family_agents
    from diffdrive_gym.tasks.line.task import LineTask
    from diffdrive_gym.tasks.parking.task import ParkingTask

    assert family_agents(ParkingTask()) == ("move_to_pose",)  # open loop, PID, LQR refuse it
    assert family_agents(LineTask()) == ("open_loop", "pid", "lqr", "ppo")
    bundle = agents_bundle(("DiffDriveParking-v0",), ("wheel",), (0.0,), (2.0,))
    spec, = bundle["agents"]
    agent = make_agent("move_to_pose", env=gym.make("DiffDriveParking-v0"))
    assert spec["agent"] == "move_to_pose" and spec["v_ref"] is None
    assert spec["gains"] == {f: getattr(agent.gains, f) for f in agent.gains.__dataclass_fields__}
    assert (spec["stop_distance"], spec["stop_heading"]) == (agent._stop_distance,
                                                             agent._stop_heading)
    assert bundle["policies"] == {}  # the hook: shipped_policy_or_none finds none yet
    assert bundle["families"]["ParkingTask"]["goal"]["n_own"] == 8
