"""The on-disk kernel cache: concurrent first builds, warm starts, corruption recovery.

Every check runs ``simulate()`` in a fresh ``python -c`` process whose cache directory
(``DIFFDRIVE_GYM_CACHE_DIR``) is a temporary one, so the user's cache is never touched.
A cold build (numba compilation; the model's source is shipped, so no sympy) takes
several seconds here, so one directory is shared by the whole module, in order: two
processes race to build it, a
warm process reuses it, then a truncated generated file and a corrupted numba cache
are each repaired by the next process (three cold phases in all).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from diffdrive_gym import RobotParams, simulate
from diffdrive_gym import cache as cache_module

REPO_ROOT = Path(__file__).resolve().parent.parent
TIMEOUT = 300  # s per process; a cold build takes ~10 s
RUN = """
import json, sys
from diffdrive_gym import RobotParams, simulate, cache
from diffdrive_gym.simulation import core, codegen
built = cache.read_checksummed(codegen.module_path("wheel", core.CORE_KERNELS)) is None
trajectory = simulate((24.0, 20.0), 1.0, params=RobotParams(K2=0.99, d=0.1))
print(json.dumps({"end": trajectory.states[-1].tolist(), "sympy": "sympy" in sys.modules,
                  "built": built}))
"""


@dataclasses.dataclass(frozen=True)
class CacheDir:
    """A temporary kernel cache and the environment that points processes at it."""

    path: Path
    env: dict[str, str]

    def start(self) -> subprocess.Popen:
        """Start ``RUN`` in a fresh interpreter (stdout/stderr piped)."""
        return subprocess.Popen([sys.executable, "-c", RUN], cwd=REPO_ROOT, env=self.env,
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)

    def run(self) -> dict:
        """Run ``RUN`` to completion; its JSON report (end state, sympy imported?, whether
        the kernel module was missing or damaged and built)."""
        return finish(self.start())

    def kernel_files(self) -> list[Path]:
        return sorted(self.path.glob("kernels_wheel_*.py"))

    def numba_files(self) -> list[Path]:
        return sorted((self.path / "__pycache__").glob("kernels_wheel_*.nb[ic]"))


def finish(process: subprocess.Popen) -> dict:
    """Wait for a ``CacheDir.start`` process; it must succeed and print its report."""
    stdout, stderr = process.communicate(timeout=TIMEOUT)
    assert process.returncode == 0, f"process failed:\n{stderr[-3000:]}"
    return json.loads(stdout.strip().splitlines()[-1])


def is_intact(path: Path) -> bool:
    """The generated file's first line carries the sha256 of the rest (the cache's format)."""
    first, _, body = path.read_bytes().partition(b"\n")
    prefix = b"# diffdrive-gym cache, sha256="
    return first.startswith(prefix) and first[len(prefix):] == hashlib.sha256(
        body).hexdigest().encode()


@pytest.fixture(scope="module")
def expected_end() -> np.ndarray:
    """The run's end state in this process (the default cache), (9,)."""
    trajectory = simulate((24.0, 20.0), 1.0, params=RobotParams(K2=0.99, d=0.1))
    return trajectory.states[-1]


@pytest.fixture(scope="module")
def cache(tmp_path_factory) -> CacheDir:
    """An empty cache directory and an environment whose processes use it."""
    path = tmp_path_factory.mktemp("kernel_cache")
    env = dict(os.environ)
    env[cache_module.CACHE_ENV_VAR] = str(path)
    env.pop("NUMBA_CACHE_DIR", None)  # numba's files go beside the generated module
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(REPO_ROOT), env.get("PYTHONPATH")]))
    return CacheDir(path=path, env=env)


@pytest.fixture(scope="module")
def first_build(cache: CacheDir) -> list[dict]:
    """Two processes started together on the empty cache: their reports."""
    assert cache.kernel_files() == []
    processes = [cache.start(), cache.start()]
    return [finish(process) for process in processes]


def test_two_processes_building_at_once_both_succeed(first_build, cache, expected_end) -> None:
    first, second = first_build
    assert first["built"] and second["built"], "an empty cache must be built"
    assert not first["sympy"] and not second["sympy"], "from the shipped model source"
    assert first["end"] == second["end"], "both builds give bit-identical results"
    np.testing.assert_allclose(first["end"], expected_end, rtol=1e-13, atol=1e-13)
    files = cache.kernel_files()
    assert len(files) == 1 and is_intact(files[0])
    assert list(cache.path.glob("*.tmp")) == [], "no temporary file left behind"
    assert cache.numba_files(), "numba cached its machine code beside the module"


def test_warm_process_does_not_import_sympy(first_build, cache, expected_end) -> None:
    report = cache.run()
    assert report["sympy"] is False and report["built"] is False
    np.testing.assert_allclose(report["end"], expected_end, rtol=1e-13, atol=1e-13)


def test_truncated_generated_file_is_rebuilt(first_build, cache, expected_end) -> None:
    """A half-written generated module fails its checksum and is regenerated."""
    (path,) = cache.kernel_files()
    text = path.read_bytes()
    path.write_bytes(text[: len(text) // 2])
    report = cache.run()
    assert report["built"] is True, "the damaged file was detected and regenerated"
    np.testing.assert_allclose(report["end"], expected_end, rtol=1e-13, atol=1e-13)
    assert is_intact(path)
    assert cache.run()["built"] is False, "and the repaired cache is warm again"


def test_tampered_generated_file_fails_the_checksum(first_build, cache, tmp_path) -> None:
    """A same-length change (bit rot that would silently change the physics) is caught."""
    (path,) = cache.kernel_files()
    text = path.read_text()
    position = text.index("def rhs(")
    tampered = text[:position] + text[position:].replace("*", "/", 1)
    assert len(tampered) == len(text) and tampered != text
    copy = tmp_path / path.name
    copy.write_text(tampered)
    assert not is_intact(copy)
    assert cache_module.read_checksummed(copy) is None  # the package's own check agrees
    assert cache_module.read_checksummed(path) is not None


def test_corrupted_numba_cache_is_rebuilt(first_build, cache, expected_end) -> None:
    """Garbage numba index files and truncated machine-code files: rebuilt, no crash."""
    files = cache.numba_files()
    assert {f.suffix for f in files} == {".nbi", ".nbc"}
    for file in files:
        if file.suffix == ".nbi":
            file.write_bytes(b"not a numba index\x00" * 8)
        else:
            file.write_bytes(file.read_bytes()[: file.stat().st_size // 2])
    report = cache.run()
    np.testing.assert_allclose(report["end"], expected_end, rtol=1e-13, atol=1e-13)
    repaired = cache.numba_files()
    assert repaired and all(f.read_bytes()[:17] != b"not a numba index" for f in repaired)
    assert cache.run()["built"] is False, "and the repaired cache is warm again"


# ------------------------------------------------- every input of the module is in the key

KEY_REPORT = """
import json, sys
import diffdrive_gym
assert diffdrive_gym.__file__.startswith(sys.argv[1]), diffdrive_gym.__file__
from diffdrive_gym.simulation import core
from diffdrive_gym.simulation.codegen import module_path
from diffdrive_gym.engine.assemble import task_module_path
from diffdrive_gym.tasks.line.task import LineTask
print(json.dumps({"core": module_path("wheel", core.CORE_KERNELS).name,
                  "env": task_module_path(LineTask(), "wheel").name}))
"""
EDITS = [  # (file in the package, text to find, replacement): each changes what is compiled
    ("simulation/codegen.py", '"""Generated by diffdrive_gym.simulation.codegen;',
     '"""Generated (edited) by codegen;'),
    ("simulation/model.py", "import sympy", "import sympy  # edited"),
    ("simulation/layout.py", "HUB_FORCE_LAWS", "HUB_FORCE_LAWS_EDITED = 1\nHUB_FORCE_LAWS"),
    ("simulation/core.py", "tmp[m] = s[m] + 0.5 * h * k1[m]", "tmp[m] = s[m] + h * k1[m] / 2.0"),
    ("engine/step.py", "return min(max(value, -bound), bound)",
     "return max(min(value, bound), -bound)"),
    ("tasks/tracking/terms.py", "return errors[ERR_CROSS_TRACK] / scale",
     "return errors[ERR_CROSS_TRACK] * (1.0 / scale)"),
]


def module_names(package_root: Path) -> dict:
    """Import the package from ``package_root`` (``-S``: no site hooks, so the editable
    install's import finder cannot take precedence) and report the module file names."""
    import sysconfig

    site_packages = sysconfig.get_paths()["purelib"]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(package_root), site_packages])}
    out = subprocess.run([sys.executable, "-S", "-c", KEY_REPORT, str(package_root)], env=env,
                         cwd=package_root, capture_output=True, text=True, timeout=TIMEOUT,
                         check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize("edit", EDITS, ids=[edit[0] for edit in EDITS])
def test_editing_any_input_of_the_generated_module_changes_its_cache_file(edit, tmp_path):
    """On a copy of the package: an edit of the generator, the model, the layout, the core
    kernels, the step or a term gives a different module file, so the stale one is never
    loaded (codegen.py, model.py, layout.py are hashed whole; kernels by their source)."""
    import shutil

    copy = tmp_path / "diffdrive_gym"
    shutil.copytree(REPO_ROOT / "diffdrive_gym", copy,
                    ignore=shutil.ignore_patterns("__pycache__"))
    before = module_names(tmp_path)
    name, old, new = edit
    source = (copy / name).read_text()
    assert old in source, f"{old!r} not in {name}"
    (copy / name).write_text(source.replace(old, new, 1))
    after = module_names(tmp_path)
    assert after["env"] != before["env"], f"editing {name} kept the env's module"
    if name in ("codegen.py", "model.py", "layout.py", "core.py"):
        assert after["core"] != before["core"], f"editing {name} kept the core module"


def test_save_figure_writes_whole_files_or_none(tmp_path: Path) -> None:
    """A figure is written under its final name only when complete, in the suffix's
    format; a figure that fails to render leaves neither the file nor a temporary."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from diffdrive_gym.cache import save_figure

    fig, ax = plt.subplots()
    ax.plot([0, 1], [0, 1])
    assert save_figure(fig, tmp_path / "line.png") == tmp_path / "line.png"
    assert (tmp_path / "line.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not plt.fignum_exists(fig.number)  # closed
    broken, ax = plt.subplots()
    ax.set_title("$\\notacommand$")  # mathtext fails when the figure is drawn
    with pytest.raises(ValueError):
        save_figure(broken, tmp_path / "broken.png")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["line.png"]
