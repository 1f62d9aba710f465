"""The on-disk kernel cache: concurrent first builds, warm starts, corruption recovery,
unusable and unsafe locations.

Every check runs ``simulate()`` in a fresh ``python -c`` process whose cache directory
(``DIFFDRIVE_GYM_CACHE_DIR``) is a temporary one, so the user's cache is never touched.
A cold build (generation + numba compilation; the model's derived source is shipped,
so no process imports sympy) takes several seconds here, so one directory is shared by
the whole module, in order: three processes start together on it and one builds while
the others wait for it, a warm process reuses it, then a
truncated generated file and a corrupted numba cache are each repaired by the next
process (three cold phases in all). Locations that cannot be used (a path under a
regular file, a read-only directory, no home directory) and directories others could
write are refused before anything is derived; the checks that need another user run
the process as uid ``OTHER_UID`` (they need root, as here; elsewhere they are skipped
with that reason).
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
from diffdrive_gym import RobotParams, simulate
from diffdrive_gym.simulation import codegen
generated = []  # modules this process wrote (codegen's one writer of generated text)
write = codegen._module_text
codegen._module_text = lambda *args: generated.append(args[0]) or write(*args)
trajectory = simulate((24.0, 20.0), 1.0, params=RobotParams(K2=0.99, d=0.1))
print(json.dumps({"end": trajectory.states[-1].tolist(), "sympy": "sympy" in sys.modules,
                  "built": bool(generated)}))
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
        this process generated the kernel module)."""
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
    """Three processes started together on the empty cache: their reports."""
    assert cache.kernel_files() == []
    processes = [cache.start() for _ in range(3)]
    return [finish(process) for process in processes]


def test_processes_starting_on_an_empty_cache_build_it_once(first_build, cache,
                                                            expected_end) -> None:
    """The first to take the lock beside the module generates and compiles it (from
    the shipped model source: no sympy); the others wait, then load its module and
    numba's machine code."""
    builders = [report for report in first_build if report["built"]]
    assert len(builders) == 1, f"{len(builders)} of 3 processes generated the module"
    assert not any(report["sympy"] for report in first_build), "from the shipped source"
    assert all(report["end"] == first_build[0]["end"] for report in first_build)
    np.testing.assert_allclose(first_build[0]["end"], expected_end, rtol=1e-13, atol=1e-13)
    files = cache.kernel_files()
    assert len(files) == 1 and is_intact(files[0])
    assert list(cache.path.glob("*.tmp")) == [], "no temporary file left behind"
    assert cache.numba_files(), "numba cached its machine code beside the module"
    assert files[0].with_name(files[0].name + ".lock").is_file()
    for path in (cache.path, cache.path / "__pycache__", *files, *cache.numba_files()):
        assert cache_module.is_private(path), f"{path} is writable by others"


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


def test_a_generated_file_others_could_write_is_rebuilt(first_build, cache,
                                                      expected_end) -> None:
    """A group-writable generated module is imported by no one: it is generated again."""
    (path,) = cache.kernel_files()
    path.chmod(0o664)
    report = cache.run()
    assert report["built"] is True
    np.testing.assert_allclose(report["end"], expected_end, rtol=1e-13, atol=1e-13)
    assert cache_module.is_private(path) and is_intact(path)


# ------------------------------------------------ locations that cannot or must not be used

OTHER_UID = 54321  # a uid with no account here
PROBE = """
import json, os, sys
from diffdrive_gym import simulate
from diffdrive_gym.cache import CacheDirError
from diffdrive_gym.simulation import codegen
generated = []  # modules this process wrote (codegen's one writer of generated text)
write = codegen._module_text
codegen._module_text = lambda *args: generated.append(args[0]) or write(*args)
if len(sys.argv) > 1:  # become a user without an account, after the imports (the
    import pwd  # noqa: F401  interpreter's own files may be readable by root alone)
    from diffdrive_gym.cache import distribution_version
    distribution_version("numba")  # imports what the cache key's version lookup needs
    uid = int(sys.argv[1])
    os.setgroups([])
    os.setresgid(uid, uid, uid)
    os.setresuid(uid, uid, uid)
try:
    simulate((24.0, 20.0), 1.0)
    report = {"error": None}
except CacheDirError as error:
    report = {"error": str(error)}
report["sympy"] = "sympy" in sys.modules
report["built"] = bool(generated)
print(json.dumps(report))
"""
needs_root = pytest.mark.skipif(os.geteuid() != 0, reason="needs root: another user's files "
                                "and a user without a home can only be made by root")


def without_permission_override() -> None:
    """preexec_fn: drop root's CAP_DAC_OVERRIDE and CAP_DAC_READ_SEARCH, so that file
    modes bind the process as they bind any user (prctl PR_CAPBSET_DROP; no-op for
    non-root, whom they bind anyway)."""
    if os.geteuid() != 0:
        return
    import ctypes

    libc = ctypes.CDLL(None, use_errno=True)
    for capability in (1, 2):  # CAP_DAC_OVERRIDE, CAP_DAC_READ_SEARCH
        if libc.prctl(24, capability, 0, 0, 0) != 0:  # PR_CAPBSET_DROP
            raise OSError(ctypes.get_errno(), "prctl(PR_CAPBSET_DROP)")


def probe(env_changes: dict[str, str | None], *args: str, preexec_fn=None) -> dict:
    """PROBE in a fresh process with ``env_changes`` (None: unset); its report."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(
        filter(None, [str(REPO_ROOT), os.environ.get("PYTHONPATH")]))}
    env.pop("NUMBA_CACHE_DIR", None)
    for name, value in env_changes.items():
        if value is None:
            env.pop(name, None)
        else:
            env[name] = value
    done = subprocess.run([sys.executable, "-c", PROBE, *args], env=env, cwd="/",
                          capture_output=True, text=True, timeout=TIMEOUT,
                          preexec_fn=preexec_fn)
    assert done.returncode == 0, done.stderr[-3000:]
    return json.loads(done.stdout.strip().splitlines()[-1])


def assert_refused(report: dict, *fragments: str) -> None:
    """Refused with a CacheDirError naming the variable, before anything was generated."""
    assert report["error"] is not None, "the cache location was accepted"
    assert cache_module.CACHE_ENV_VAR in report["error"]
    for fragment in fragments:
        assert fragment.lower() in report["error"].lower(), report["error"]
    assert report["built"] is False and report["sympy"] is False, (
        "a module was generated before the location was checked")


def test_a_cache_path_under_a_regular_file_is_refused(tmp_path: Path) -> None:
    (tmp_path / "file").write_text("not a directory")
    report = probe({cache_module.CACHE_ENV_VAR: str(tmp_path / "file" / "cache")})
    assert_refused(report, "cannot be created", "not a directory")
    report = probe({cache_module.CACHE_ENV_VAR: str(tmp_path / "file")})
    assert_refused(report, "is not a directory")


def test_a_read_only_cache_is_refused_before_deriving(tmp_path: Path) -> None:
    """An empty read-only directory: nothing can be built there, said at once (root is
    bound by the mode too, without its override capability)."""
    read_only = tmp_path / "read_only"
    read_only.mkdir(mode=0o555)
    read_only.chmod(0o555)
    report = probe({cache_module.CACHE_ENV_VAR: str(read_only)},
                   preexec_fn=without_permission_override)
    assert_refused(report, "cannot be written")
    report = probe({cache_module.CACHE_ENV_VAR: str(read_only / "below")},
                   preexec_fn=without_permission_override)
    assert_refused(report, "cannot be created")


def test_a_read_only_warm_cache_is_used(first_build, cache, expected_end,
                                        tmp_path: Path) -> None:
    """A read-only copy of a built cache serves what it holds (no lock, no writes)."""
    import shutil

    copy = tmp_path / "warm_read_only"
    shutil.copytree(cache.path, copy)
    for path in [copy, *copy.rglob("*")]:
        path.chmod(path.stat().st_mode & ~0o222)
    report = probe({cache_module.CACHE_ENV_VAR: str(copy)},
                   preexec_fn=without_permission_override)
    assert report["error"] is None and report["built"] is False and report["sympy"] is False


@needs_root
def test_no_home_directory_is_refused_naming_the_variable() -> None:
    report = probe({"HOME": None, "XDG_CACHE_HOME": None, cache_module.CACHE_ENV_VAR: None},
                   str(OTHER_UID))
    assert_refused(report, "no home directory")


@pytest.mark.parametrize("loose_bits", [0o020, 0o002], ids=["group-writable", "world-writable"])
def test_a_cache_others_can_write_is_refused(loose_bits: int, tmp_path: Path) -> None:
    """As ssh refuses a loose key file: the cache's modules are imported."""
    shared = tmp_path / "shared"
    shared.mkdir()
    shared.chmod(0o755 | loose_bits)
    report = probe({cache_module.CACHE_ENV_VAR: str(shared)})
    assert_refused(report, "is writable by", "chmod go-w")
    numba_dir = tmp_path / "private" / "__pycache__"
    numba_dir.mkdir(parents=True)
    numba_dir.parent.chmod(0o700)
    numba_dir.chmod(0o755 | loose_bits)
    report = probe({cache_module.CACHE_ENV_VAR: str(numba_dir.parent)})
    assert_refused(report, "__pycache__", "is writable by")


@needs_root
def test_a_cache_owned_by_another_user_is_refused(tmp_path: Path) -> None:
    theirs = tmp_path / "theirs"
    theirs.mkdir(mode=0o755)
    os.chown(theirs, OTHER_UID, -1)
    report = probe({cache_module.CACHE_ENV_VAR: str(theirs)})
    assert_refused(report, f"owned by uid {OTHER_UID}")


def test_a_new_cache_directory_is_private(tmp_path: Path) -> None:
    """Created 0700 with numba's __pycache__, whatever the umask."""
    target = tmp_path / "new" / "cache"
    env = {**os.environ, cache_module.CACHE_ENV_VAR: str(target)}
    code = ("import os; os.umask(0o002); from diffdrive_gym import cache; "
            "print(cache.private_cache_dir())")
    subprocess.run([sys.executable, "-c", code], env=env, check=True, timeout=TIMEOUT,
                   cwd=REPO_ROOT)
    for path in (target, target / "__pycache__"):
        assert path.stat().st_mode & 0o777 == 0o700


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
    ("tasks/tracking/terms.py", "return quantities[QTY_CROSS_TRACK_ERROR] / scale",
     "return quantities[QTY_CROSS_TRACK_ERROR] * (1.0 / scale)"),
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
