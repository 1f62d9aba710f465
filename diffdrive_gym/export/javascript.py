"""The model and the env's compiled step as JavaScript, for the browser page.

- :func:`model_js`: the model's ``constants(p, c)`` and ``rhs(s, v, c, out)`` printed by
  sympy's JavaScript printer from the shared hoist/cse pipeline
  (:func:`diffdrive_gym.simulation.model_source.model_code`, the one behind the numba kernels
  and the C header), as ``(function () { ...; return {constants, rhs, N_CONSTANTS}; })()``.
- :func:`kernels_js`: any kernel module that
  :func:`~diffdrive_gym.simulation.codegen.load_kernels` compiles (the core's RK4 for
  ``simulate``; an env's step with its task's terms), translated from its generated text
  by :mod:`diffdrive_gym.export.kernel_js`.
- :func:`task_kernels_js`: the module of one task structure, the engine's own inputs.

The two are joined in the page as ``factory(model)``: the translated module calls the
model's functions exactly where the numba module calls its own.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

from diffdrive_gym import cache
from diffdrive_gym.export.kernel_js import TranslatedModule, translate_module
from diffdrive_gym.simulation import core
from diffdrive_gym.simulation.codegen import _index_name, module_text, printed_model
from diffdrive_gym.simulation.layout import (
    KERNEL_CONSTANTS,
    check_hub_force,
)

SMALL_POWERS = 4
"""Integer powers up to this exponent are printed as products (x*x), as numba compiles
them, instead of Math.pow."""


def _printer():
    import sympy as sp
    from sympy.printing.jscode import JavascriptCodePrinter

    class Printer(JavascriptCodePrinter):
        def _print_Pow(self, expr):
            base, exponent = expr.args
            if exponent.is_Integer and 1 < abs(int(exponent)) <= SMALL_POWERS:
                factor = self.parenthesize(base, sp.printing.precedence.PRECEDENCE["Mul"])
                product = "*".join([factor] * abs(int(exponent)))
                return f"({product})" if exponent > 0 else f"(1/({product}))"
            return super()._print_Pow(expr)

    return Printer()


def _model_cache_path(hub_force: str) -> Path:
    here = Path(__file__).resolve()
    simulation = here.parent.parent / "simulation"
    key = cache.content_key([hub_force, *cache.source_of(
        here, simulation / "codegen.py", simulation / "model.py", simulation / "layout.py")],
        toolchain=("sympy",))
    return cache.cache_dir() / f"model_{hub_force}_{key}.js"


def model_js(hub_force: str) -> str:
    """JavaScript of the model for one hub-force law, cached beside the kernels (cold:
    the sympy derivation, seconds; warm: a file read)."""
    hub_force = check_hub_force(hub_force)
    path = _model_cache_path(hub_force)
    cached = cache.read_checksummed(path)
    if cached is not None:
        return cached.decode()
    text = _print_model(hub_force)
    try:
        cache.write_checksummed(path, text.encode())
    except OSError:
        pass  # a read-only cache only costs the next build the derivation
    return text


def _print_model(hub_force: str) -> str:
    m = printed_model(hub_force, _printer(), only_used=True)
    lines = ["(function () {", '"use strict";']
    lines += [f"const {name} = {value};" for name, value in sorted(KERNEL_CONSTANTS.items())]
    lines += [f"const N_CONSTANTS = {m.n_constants};", "function constants(p, c) {"]
    lines += [f"    const {name} = p[{_index_name('P_', k)}];" for name, k in m.parameters]
    lines += [f"    const {symbol} = {text};" for symbol, text in m.constant_subs]
    lines += [f"    c[{k}] = {text};" for k, text, _ in m.constants]
    lines += ["}", "function rhs(s, v, c, out) {"]
    lines += [f"    const {name} = s[{_index_name('S_', k)}];" for name, k in m.states]
    lines += [f"    const {name} = v[{_index_name('V_', k)}];" for name, k in m.inputs]
    lines += [f"    const {symbol} = c[{k}];" for symbol, k in m.loaded]
    lines += [f"    const {symbol} = {text};" for symbol, text in m.subs]
    lines += [f"    out[{_index_name('S_', k)}] = {text};" for k, text in m.derivatives]
    lines += ["}", f'return {{constants, rhs, N_CONSTANTS, hub_force: "{hub_force}"}};',
              "})()"]
    return "\n".join(lines)


def kernels_js(hub_force: str, functions: Sequence[Callable | str],
               constants: Mapping[str, int | float] | None = None) -> TranslatedModule:
    """The kernel module ``load_kernels(hub_force, functions, constants)`` compiles, in
    JavaScript (the same generated text, translated)."""
    return translate_module(module_text(hub_force, functions, constants))


def core_kernels_js(hub_force: str) -> TranslatedModule:
    """The core module (``core.kernels``): ``rk4_trajectory``, ``rhs_jacobian``."""
    return kernels_js(hub_force, core.CORE_KERNELS)


def task_kernels_js(task, hub_force: str) -> TranslatedModule:
    """The env's step for ``task`` (a TrackingTask) under ``hub_force``: the module the
    engine compiles for it (:mod:`diffdrive_gym.engine.assemble`), translated."""
    from diffdrive_gym.engine import assemble

    functions, constants, _ = assemble._module_inputs(task)
    return kernels_js(hub_force, functions, constants)
