"""The C99 model header compiled to WebAssembly: the page's measured alternative route.

:func:`model_wasm` compiles ``diffdrive_model.h`` (:mod:`diffdrive_gym.export.model_header`)
for ``wasm32-wasi`` with Debian's clang, lld and wasi-libc (libm for sin, cos, sqrt; no
other import), exporting ``diffdrive_constants``, ``diffdrive_rhs_c``, ``diffdrive_rk4``,
``diffdrive_stable_substeps`` and a scratch buffer. :data:`WASM_GLUE` (``render/assets/wasm.js``) is
the JavaScript that instantiates it from base64 (no ``fetch``: the page works from ``file://``) and
registers it as a backend of ``diffdrive.js``:

- ``diffdrive.backends.wasm.simulate(spec)``: ``simulate()`` with ``diffdrive_rk4`` per
  sample and ``diffdrive_stable_substeps``;
- ``diffdrive.backends.wasm.models[law]``: ``{constants, rhs}`` calling the wasm model,
  which an env's translated step takes in place of the JavaScript model
  (``new diffdrive.Env(id, {...}, {model: "wasm"})``).

``scripts/web_benchmark.py`` measures this route against the JavaScript one (sympy's
JavaScript printer) in headless Chromium for speed and fidelity; the page ships the
JavaScript route (see the README's figures).
"""

from __future__ import annotations

import base64
import shutil
import subprocess
import tempfile
from pathlib import Path

from diffdrive_gym.export.model_header import model_header
from diffdrive_gym.simulation.layout import check_hub_force

EXPORTS = ("diffdrive_constants", "diffdrive_rhs_c", "diffdrive_rk4",
           "diffdrive_stable_substeps", "diffdrive_wasm_buffer")
BUFFER_DOUBLES = 4096
"""Doubles in the scratch buffer the JavaScript glue passes arrays through."""

_WRAPPER = """\
#define DIFFDRIVE_API
#include "diffdrive_model.h"
static double buffer[%d];
double *diffdrive_wasm_buffer(void) { return buffer; }
"""


def clang() -> str:
    """The clang that targets wasm32-wasi, or ValueError saying what to install."""
    path = shutil.which("clang")
    if path is None:
        raise ValueError("compiling the model to WebAssembly needs clang, lld and wasi-libc "
                         "(apt-get install clang lld wasi-libc libclang-rt-dev-wasm32)")
    return path


def model_wasm(hub_force: str = "wheel") -> bytes:
    """The model header for ``hub_force`` compiled to a WebAssembly module (-O2)."""
    hub_force = check_hub_force(hub_force)
    with tempfile.TemporaryDirectory() as directory:
        root = Path(directory)
        (root / "diffdrive_model.h").write_text(model_header(hub_force))
        (root / "model.c").write_text(_WRAPPER % BUFFER_DOUBLES)
        command = [clang(), "--target=wasm32-wasi", "-O2", "-nostartfiles",
                   "-Wl,--no-entry", "-Wl,--strip-all",
                   *(f"-Wl,--export={name}" for name in EXPORTS),
                   "-o", str(root / "model.wasm"), str(root / "model.c")]
        result = subprocess.run(command, capture_output=True, text=True)
        if result.returncode != 0:
            raise ValueError(f"clang could not compile the model to WebAssembly:\n"
                             f"{result.stderr.strip()}\n(needs lld, wasi-libc and "
                             "libclang-rt-dev-wasm32)")
        return (root / "model.wasm").read_bytes()


def wasm_source(hub_forces: tuple[str, ...] = ("wheel", "post")) -> str:
    """JavaScript registering the compiled models (base64) and :data:`WASM_GLUE`."""
    modules = ",\n".join(f'"{law}": "{base64.b64encode(model_wasm(law)).decode()}"'
                         for law in hub_forces)
    return f"diffdrive.wasmModules = {{\n{modules}\n}};\n" + WASM_GLUE.read_text()


WASM_GLUE = Path(__file__).resolve().parent.parent / "render" / "assets" / "wasm.js"
"""The JavaScript that instantiates the modules and registers the ``wasm`` backend."""
