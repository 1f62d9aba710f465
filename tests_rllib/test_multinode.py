"""The multi-node recipe, run for real: two Ray nodes on the loopback address.

A head node (1 CPU) and a second node (1 CPU, custom resource ``worker_node``) started
with ``ray start --block`` in their own process groups and temp dirs; a short
``train_rllib.py --address ... --runner-resources '{"worker_node": 1}'`` whose env
runner must land on the second node (with the bare id and the worker setup hook, the
env route that needs a ``ray.init`` of its own); then both nodes are stopped by their process
groups (never ``ray stop``, which would end every Ray process on the machine, other
users' included), and any process still naming our temp dir is killed by pid.

Token authentication as the README's recipe does it, with an empty HOME per "machine"
(nothing of the user's ``~/.ray`` is read or written): ``RAY_AUTH_MODE=token`` everywhere,
``ray get-auth-token --generate`` in the head's HOME, a copy in the second node's
``~/.ray/auth_token``, and ``RAY_AUTH_TOKEN_PATH`` for the driver. A second node without the
token is refused; a driver without one is stopped by the scripts before Ray starts.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest
from conftest import AUTH_VARS, RAY, REPO, generate_token, short_tmpdir

from diffdrive_gym.cache import cache_dir

START_TIMEOUT_S = 90.0
TRAIN_TIMEOUT_S = 240.0
READY = "block forever"
# Ray turns 127.0.0.1 into the host's routable IP (services.resolve_ip_for_localhost), so
# each node gets a loopback address of its own from 127.0.0.0/8 instead.
HEAD_IP, WORKER_IP = "127.0.0.2", "127.0.0.3"  # what `ray start --block` prints once the node is up


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def own_ports() -> list[str]:
    """Free ports for the per-node services whose defaults are fixed numbers (another
    Ray on this machine, e.g. a colleague's, may hold them)."""
    return [f"--dashboard-agent-listen-port={free_port()}",
            f"--metrics-export-port={free_port()}"]


def machine_env(home: Path, **auth: str) -> dict[str, str]:
    """The environment of one machine of the test cluster: an empty HOME of its own, token
    authentication on, no token but ``auth``'s (neither the user's nor the session's).
    The kernel cache stays the test's (content-hashed: sharing it is safe)."""
    home.mkdir(exist_ok=True)
    env = {k: v for k, v in os.environ.items() if k not in AUTH_VARS}
    return {**env, "HOME": str(home), "DIFFDRIVE_GYM_CACHE_DIR": str(cache_dir()),
            "RAY_AUTH_MODE": "token", "RAY_DEDUP_LOGS": "0", **auth}


def start_node(args: list[str], log: Path, env: dict[str, str]) -> subprocess.Popen:
    """``ray start --block ARGS`` in a new session; returns once the node is up."""
    handle = open(log, "w")  # noqa: SIM115 - closed with the process
    proc = subprocess.Popen([RAY, "start", "--block", "--disable-usage-stats", *args],
                            stdout=handle, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                            start_new_session=True, env=env)
    deadline = time.monotonic() + START_TIMEOUT_S
    while READY not in log.read_text():
        if proc.poll() is not None or time.monotonic() > deadline:
            raise RuntimeError(f"ray start {args} failed:\n{log.read_text()[-3000:]}")
        time.sleep(0.5)
    return proc


def stop_node(proc: subprocess.Popen, timeout: float = 10.0) -> None:
    """SIGTERM the node's process group, SIGKILL it if it lingers (a throwaway test
    cluster: no need to wait out Ray's 30 s drain)."""
    for sig in (signal.SIGTERM, signal.SIGKILL):
        try:
            os.killpg(proc.pid, sig)
        except ProcessLookupError:
            return
        try:
            proc.wait(timeout=timeout)
            return
        except subprocess.TimeoutExpired:
            continue


def kill_stragglers(marker: str) -> list[int]:
    """Kill (by pid) processes whose command line names ``marker`` (our temp dir)."""
    killed = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit() or int(entry.name) == os.getpid():
            continue
        try:
            cmdline = (entry / "cmdline").read_bytes().replace(b"\0", b" ").decode()
        except OSError:
            continue
        if marker in cmdline:
            try:
                os.kill(int(entry.name), signal.SIGKILL)
                killed.append(int(entry.name))
            except ProcessLookupError:
                pass
    return killed


@pytest.mark.parametrize(("script", "token_path"), [("train_rllib.py", None),
                                                   ("train_rllib.py", "no_such_token_file"),
                                                   ("tune_rllib.py", None)])
def test_address_without_a_token_is_a_clear_error_before_ray_starts(
        tmp_path: Path, script: str, token_path: str | None) -> None:
    """From an empty HOME (no ~/.ray), with token authentication on: exit 2 and a message
    naming what is missing, not Ray's AuthenticationError (exit 1) from ``ray.init``."""
    home = tmp_path / "home"
    auth = {"RAY_AUTH_TOKEN_PATH": token_path} if token_path else {}
    axis = ["--env-key", "v_ref", "--env-values", "1.0"] if script == "tune_rllib.py" else []
    run = subprocess.run([sys.executable, str(REPO / "scripts" / script), *axis,
                          "--address", f"{HEAD_IP}:{free_port()}", "--out", "never"],
                         env=machine_env(home, **auth), capture_output=True, text=True,
                         timeout=TRAIN_TIMEOUT_S, cwd=tmp_path)
    assert run.returncode == 2, run.stdout[-2000:] + run.stderr[-4000:]
    assert "Traceback" not in run.stderr and not (tmp_path / "never").exists()
    if token_path:
        assert f"RAY_AUTH_TOKEN_PATH={token_path}: no such file" in run.stderr
    else:
        for named in ("RAY_AUTH_TOKEN", "RAY_AUTH_TOKEN_PATH", str(home / ".ray/auth_token"),
                      "ray get-auth-token", "RAY_AUTH_MODE=token"):
            assert named in run.stderr, run.stderr
    assert list(home.iterdir()) == []  # HOME as empty as it was: no token made


def test_env_runners_run_on_the_second_loopback_node(tmp_path: Path) -> None:
    temp_dir = short_tmpdir("rmn_")
    head_dir, worker_dir = f"{temp_dir}/h", f"{temp_dir}/w"
    port = free_port()
    address = f"{HEAD_IP}:{port}"
    head_home, worker_home, driver_home = (tmp_path / f"{name}_home"
                                           for name in ("head", "worker", "driver"))
    worker_args = [f"--address={address}", "--num-cpus=1", f"--node-ip-address={WORKER_IP}",
                   '--resources={"worker_node": 1}']
    hyperparams = tmp_path / "hp.yml"
    hyperparams.write_text(json.dumps({"DiffDriveLine-v0": {
        "rollout_fragment_length": 32, "minibatch_size": 256, "num_epochs": 1,
        "model": {"fcnet_hiddens": [32, 32]}}}))
    nodes: list[subprocess.Popen] = []
    try:
        token = generate_token(head_home)  # on the head: ~/.ray/auth_token
        nodes.append(start_node(
            ["--head", f"--port={port}", "--num-cpus=1", f"--node-ip-address={HEAD_IP}",
             "--include-dashboard=false", f"--temp-dir={head_dir}", *own_ports()],
            tmp_path / "head.log", machine_env(head_home)))

        refused = subprocess.run(  # a second node without the token does not join
            [RAY, "start", "--disable-usage-stats", *worker_args,
             f"--temp-dir={temp_dir}/x", *own_ports()],
            env=machine_env(tmp_path / "tokenless_home"), stdin=subprocess.DEVNULL,
            capture_output=True, text=True, timeout=START_TIMEOUT_S)
        assert refused.returncode != 0
        assert "token" in refused.stdout + refused.stderr, refused.stdout + refused.stderr

        (worker_home / ".ray").mkdir(parents=True)  # the copy to the other machine
        shutil.copy2(token, worker_home / ".ray" / "auth_token")
        nodes.append(start_node([*worker_args, f"--temp-dir={worker_dir}", *own_ports()],
                                tmp_path / "worker.log", machine_env(worker_home)))

        out = tmp_path / "run"
        run = subprocess.run(
            [sys.executable, str(REPO / "scripts" / "train_rllib.py"), "--address", address,
             "--node-ip-address", HEAD_IP, "--route", "setup_hook",  # the bare id + hook
             "--num-env-runners", "1", "--envs-per-runner", "16", "--timesteps", "500",
             "--runner-resources", '{"worker_node": 1}', "--hyperparams", str(hyperparams),
             "--out", str(out)],
            env=machine_env(driver_home, RAY_AUTH_TOKEN_PATH=str(token)),
            capture_output=True, text=True, timeout=TRAIN_TIMEOUT_S, cwd=REPO)
        assert run.returncode == 0, run.stdout[-2000:] + run.stderr[-4000:]
        summary = json.loads((out / "summary.json").read_text())
        alive = [n for n in summary["nodes"] if n["alive"]]
        assert sorted(n["address"] for n in alive) == [HEAD_IP, WORKER_IP]  # loopback only
        second = [n["node_id"] for n in alive if n["resources"].get("worker_node")]
        assert [n["address"] for n in alive if n["node_id"] in second] == [WORKER_IP]
        assert summary["env_runner_nodes"] == second  # the one runner ran on node 2
        assert summary["cluster_cpus"] == 2.0 and summary["steps"] >= 500
        assert summary["route"] == "setup_hook"  # the hook ran on the second node too
    finally:
        for proc in reversed(nodes):
            stop_node(proc)
        kill_stragglers(temp_dir)
        shutil.rmtree(temp_dir, ignore_errors=True)
    assert all(proc.poll() is not None for proc in nodes)
    for home in (tmp_path / "tokenless_home", driver_home):  # nothing made a token there
        assert not (home / ".ray").exists()
