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
        assert {"step_batch", "observe_rows"} <= set(module.entry_points)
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
