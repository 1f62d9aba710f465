"""Record episodes from the envs and replay them side by side in the browser.

- :class:`RecordEpisodes` (a Gymnasium wrapper of a single env) and
  :class:`RecordVectorEpisodes` (a ``VectorWrapper`` of a vector env, every autoreset
  mode) keep each finished episode as an :class:`EpisodeRecord`: time, poses, wheel
  angles, actions, cross-track errors, speeds, rewards, the task's readout (the parking
  task: distance and heading to the goal), how it ended (a success, for a task with
  one), and the task's drawing (a line, a path, the goal pose) and the robot's size, all
  read from the env (``info`` and the robot's state).
- :func:`record_episode` runs an agent (``agents.make_agent``; anything with ``reset()``
  and ``act(obs)``) for one episode and returns its record.
- :func:`save_episodes` / :func:`load_episodes`: the records as JSON.
- :func:`write_replay`: an offline HTML page (``DIR/index.html``, works from ``file://``)
  showing the episodes of each case side by side on the same track, one panel per agent,
  with a time slider, play/pause and play speed, and their task's first readout row
  (the cross-track error; the distance to the goal).

::

    env = RecordEpisodes(gym.make("DiffDriveLine-v1"), label="lqr")
    record_episode(env, make_agent("lqr", env=env), seed=0, case="post",
                   options={"motor_constants": (1.0, 0.99)})
    write_replay("outputs/replay", env.episodes)
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode, VectorWrapper

from diffdrive_gym.cache import write_atomically
from diffdrive_gym.render.web import (
    drawing_shapes,
    float32_base64,
    readout_rows,
    robot_shape,
    write_files,
)
from diffdrive_gym.simulation.layout import S_PHI1, S_PHI2

REPLAY_ASSETS: tuple[str, ...] = ("style.css", "diffdrive.js", "draw.js", "replay.js")
"""The static files of a replay page (beside its ``index.html`` and ``replay-data.js``)."""
_SERIES = ("poses", "wheel_angles", "actions", "cross_track_errors", "speeds", "rewards",
           "readings")


@dataclasses.dataclass
class EpisodeRecord:
    """One episode, sampled every control step (n steps: n + 1 states, n actions).

    Attributes:
        label: who drove (the agent's name).
        case: which episode (e.g. the evaluation set's name for it).
        env_id: the env's registered id (None for an unregistered env).
        dt: s, the control step.
        poses: (n + 1, 3) x m, y m, theta rad of the wheel-base centre.
        wheel_angles: (n + 1, 2) rad, phi1, phi2.
        actions: (n, 2) the commanded actions, clipped to [-1, 1] as applied.
        cross_track_errors: (n + 1,) m; NaN for a task that has none (the parking task).
        speeds: (n + 1,) m/s.
        rewards: (n,).
        terminated, truncated: how it ended (both False if it was cut short).
        drawing: the task's reference or goal as the page draws it
            (:func:`diffdrive_gym.render.web.drawing_shapes`).
        robot: the robot's drawn size (:func:`diffdrive_gym.render.web.robot_shape`).
        readout: the task's readout rows (:func:`diffdrive_gym.render.web.readout_rows`).
        readings: (n + 1, len(readout)) their values, ``factor * info[quantity]``.
        success: ``info["is_success"]`` at the end, or None for a task without success.
    """

    label: str
    case: str
    env_id: str | None
    dt: float
    poses: np.ndarray
    wheel_angles: np.ndarray
    actions: np.ndarray
    cross_track_errors: np.ndarray
    speeds: np.ndarray
    rewards: np.ndarray
    terminated: bool
    truncated: bool
    drawing: list[dict[str, Any]]
    robot: dict[str, float]
    readout: list[dict[str, Any]] = dataclasses.field(default_factory=list)
    readings: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros((0, 0)))
    success: bool | None = None

    def __post_init__(self) -> None:
        if not self.readout and np.size(self.readings) == 0:  # a record without readout
            self.readings = np.zeros((self.n_steps + 1, 0))

    @property
    def n_steps(self) -> int:
        return len(self.actions)

    @property
    def t(self) -> np.ndarray:
        """(n + 1,) s, the time of each state."""
        return self.dt * np.arange(self.n_steps + 1)

    def summary(self) -> dict[str, float]:
        """The return, the duration (s) and, for a task with a cross-track error, mean |e|
        (m)."""
        summary = {"return": float(np.sum(self.rewards)), "duration_s": self.n_steps * self.dt}
        if np.all(np.isfinite(self.cross_track_errors)):
            summary["mean_abs_cte_m"] = float(np.mean(np.abs(self.cross_track_errors)))
        return summary

    def to_json(self) -> dict[str, Any]:
        """The record as JSON-able values (arrays as nested lists)."""
        data = dataclasses.asdict(self)
        for name in _SERIES:
            data[name] = np.asarray(getattr(self, name)).tolist()
        return data

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> EpisodeRecord:
        """The record :meth:`to_json` wrote; ValueError for missing fields or bad shapes."""
        fields = [f.name for f in dataclasses.fields(cls)]
        missing = dataclasses.MISSING
        required = [f.name for f in dataclasses.fields(cls)
                    if f.default is missing and f.default_factory is missing]
        absent = sorted(set(required) - set(data))
        if absent:
            raise ValueError(f"an episode record needs {absent}")
        values = {name: data[name] for name in fields if name in data}
        for name in _SERIES:
            if name in values:
                values[name] = np.asarray(data[name], dtype=np.float64)
        record = cls(**values)
        record.check()
        return record

    def check(self) -> None:
        """ValueError unless the arrays have the shapes of one n-step episode."""
        n = self.n_steps
        shapes = {"poses": (n + 1, 3), "wheel_angles": (n + 1, 2), "actions": (n, 2),
                  "cross_track_errors": (n + 1,), "speeds": (n + 1,), "rewards": (n,),
                  "readings": (n + 1, len(self.readout))}
        for name, shape in shapes.items():
            if np.shape(getattr(self, name)) != shape:
                raise ValueError(f"{name} must have shape {shape} for {n} steps, "
                                 f"got {np.shape(getattr(self, name))}")


class _Builder:
    """One episode being recorded."""

    def __init__(self, label: str, case: str, env_id: str | None, dt: float,
                 drawing: list, robot: dict, readout: list, info: dict,
                 wheels: np.ndarray) -> None:
        self.meta = (label, case, env_id, dt, drawing, robot)
        self.readout = readout
        self.poses: list[np.ndarray] = []
        self.wheels: list[np.ndarray] = []
        self.errors: list[float] = []
        self.speeds: list[float] = []
        self.readings: list[list[float]] = []
        self.actions: list[np.ndarray] = []
        self.rewards: list[float] = []
        self.success: bool | None = None
        self._read(info, wheels)

    def _read(self, info: dict, wheels: np.ndarray) -> None:
        self.poses.append(np.asarray(info["pose"], dtype=np.float64))
        self.wheels.append(np.asarray(wheels, dtype=np.float64))
        self.errors.append(float(info.get("cross_track_error", np.nan)))
        self.speeds.append(float(info["speed"]))
        self.readings.append([row["factor"] * float(info[row["quantity"]])
                              for row in self.readout])
        if "is_success" in info:
            self.success = bool(info["is_success"])

    def add(self, action: Any, reward: float, info: dict, wheels: np.ndarray) -> None:
        self.actions.append(np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0))
        self.rewards.append(float(reward))
        self._read(info, wheels)

    def finish(self, terminated: bool, truncated: bool) -> EpisodeRecord:
        label, case, env_id, dt, drawing, robot = self.meta
        return EpisodeRecord(label, case, env_id, dt, np.array(self.poses),
                             np.array(self.wheels), np.array(self.actions).reshape(-1, 2),
                             np.array(self.errors), np.array(self.speeds),
                             np.array(self.rewards), bool(terminated), bool(truncated),
                             drawing, robot, self.readout,
                             np.array(self.readings).reshape(-1, len(self.readout)),
                             self.success)


def _inner(env: Any) -> Any:
    from diffdrive_gym.envs.base import TaskEnvMixin

    inner = env.unwrapped
    if not isinstance(inner, TaskEnvMixin):
        raise ValueError(f"env must be a diffdrive-gym env (or a wrapper of one), got {env!r}")
    return inner


def _env_id(env: Any) -> str | None:
    spec = getattr(env, "spec", None) or getattr(env.unwrapped, "spec", None)
    return getattr(spec, "id", None)


def _row_info(info: dict[str, Any], j: int) -> dict[str, Any]:
    """Robot j's values of a vector env's info (the keys a record reads)."""
    return {key: value[j] for key, value in info.items()
            if not key.startswith("_") and key not in ("final_info", "final_obs")}


class RecordEpisodes(gym.Wrapper):
    """Records every episode of a single diffdrive-gym env into ``episodes``.

    Args:
        env: the env (or any wrapper of one).
        label: who drives (shown on the replay page), e.g. the agent's name.

    Set ``case`` before a reset to name the episode that reset starts. An episode is
    kept when it ends (terminated or truncated), or, cut short, at the next reset or at
    :meth:`close` (both flags False then).
    """

    def __init__(self, env: gym.Env, label: str = "") -> None:
        super().__init__(env)
        self.label = label
        self.case = ""
        self.episodes: list[EpisodeRecord] = []
        self._current: _Builder | None = None

    def _wheels(self) -> np.ndarray:
        return _inner(self.env).batch.states[0, S_PHI1:S_PHI2 + 1].copy()

    def _keep(self, terminated: bool = False, truncated: bool = False) -> None:
        if self._current is not None and self._current.actions:
            self.episodes.append(self._current.finish(terminated, truncated))
        self._current = None

    def reset(self, **kwargs: Any) -> tuple[Any, dict[str, Any]]:
        """Keep the episode cut short (if any), reset, and start recording the next one."""
        self._keep()
        obs, info = self.env.reset(**kwargs)
        inner = _inner(self.env)
        self._current = _Builder(self.label, self.case, _env_id(self.env), inner.task.control_dt,
                                 drawing_shapes(inner.task.shapes(inner.batch.geometry[0])),
                                 robot_shape(inner.params), readout_rows(inner.task), info,
                                 self._wheels())
        return obs, info

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        """Step and record; an episode that ends is kept in ``episodes``."""
        obs, reward, terminated, truncated, info = self.env.step(action)
        if self._current is not None:
            self._current.add(action, reward, info, self._wheels())
            if terminated or truncated:
                self._keep(terminated, truncated)
        return obs, reward, terminated, truncated, info

    def close(self) -> None:
        """Keep the episode cut short (if any) and close the env."""
        self._keep()
        super().close()


class RecordVectorEpisodes(VectorWrapper):
    """Records every episode of every sub-env of a diffdrive-gym vector env.

    Args:
        env: the vector env (``gym.make_vec(...)`` of a diffdrive-gym id, or a wrapper).
        label: who drives, for every sub-env's episodes.

    Works with each autoreset mode: NEXT_STEP (an ended env's next step starts its new
    episode), SAME_STEP (``final_info`` ends the episode, the step's info starts the next)
    and DISABLED (``reset_mask`` starts new ones). Episodes cut short are kept at
    :meth:`close`. ``case`` names the episodes reset starts.
    """

    def __init__(self, env: Any, label: str = "") -> None:
        super().__init__(env)
        self.label = label
        self.case = ""
        self.episodes: list[EpisodeRecord] = []
        n = self.num_envs
        self._current: list[_Builder | None] = [None] * n
        self._restart = np.zeros(n, dtype=bool)

    def _wheels(self, j: int) -> np.ndarray:
        return _inner(self.env).batch.states[j, S_PHI1:S_PHI2 + 1].copy()

    def _start(self, j: int, info: dict[str, Any]) -> None:
        inner = _inner(self.env)
        self._current[j] = _Builder(
            self.label, self.case, _env_id(self.env), inner.task.control_dt,
            drawing_shapes(inner.batch.tasks[j].shapes(inner.batch.geometry[j])),
            robot_shape(inner.params), readout_rows(inner.batch.tasks[j]), _row_info(info, j),
            self._wheels(j))

    def _keep(self, j: int, terminated: bool = False, truncated: bool = False) -> None:
        current = self._current[j]
        if current is not None and current.actions:
            self.episodes.append(current.finish(terminated, truncated))
        self._current[j] = None

    def reset(self, *, seed: Any = None, options: Any = None) -> tuple[Any, dict[str, Any]]:
        """Reset (the ``reset_mask`` envs, or all); their recording starts anew."""
        mask = np.ones(self.num_envs, dtype=bool)
        if isinstance(options, dict) and "reset_mask" in options:
            mask = np.asarray(options["reset_mask"], dtype=bool)
        obs, info = self.env.reset(seed=seed, options=options)
        for j in np.flatnonzero(mask):
            self._keep(j)
            self._start(j, info)
            self._restart[j] = False
        return obs, info

    def step(self, actions: Any) -> tuple[Any, Any, Any, Any, dict[str, Any]]:
        """Step every env and record; each episode that ends is kept in ``episodes``."""
        obs, rewards, terminated, truncated, info = self.env.step(actions)
        mode = _inner(self.env).autoreset_mode
        actions = np.asarray(actions)
        for j in range(self.num_envs):
            if self._restart[j]:  # NEXT_STEP: this step started env j's new episode
                self._restart[j] = False
                self._start(j, info)
                continue
            current = self._current[j]
            if current is None:
                continue
            ended = bool(terminated[j] or truncated[j])
            if ended and mode is AutoresetMode.SAME_STEP:
                # the state is already the new episode's: the wheels as one step before
                current.add(actions[j], rewards[j], _row_info(info["final_info"], j),
                            current.wheels[-1])
                self._keep(j, terminated[j], truncated[j])
                self._start(j, info)
                continue
            current.add(actions[j], rewards[j], _row_info(info, j), self._wheels(j))
            if ended:
                self._keep(j, terminated[j], truncated[j])
                self._restart[j] = mode is AutoresetMode.NEXT_STEP
        return obs, rewards, terminated, truncated, info

    def close(self, **kwargs: Any) -> None:
        """Keep the episodes cut short and close the vector env."""
        for j in range(self.num_envs):
            self._keep(j)
        super().close(**kwargs)


def record_episode(env: gym.Env, agent: Any, *, seed: int | None = None,
                   options: dict[str, Any] | None = None, label: str | None = None,
                   case: str = "", max_steps: int | None = None) -> EpisodeRecord:
    """One episode of ``agent`` (``reset()``, ``act(obs)``) in ``env``, recorded.

    ``env`` may already be a :class:`RecordEpisodes` (its ``episodes`` then keep the
    record too); label: default the agent's ``name``; max_steps: stop
    earlier than the env's own end (the record is then neither terminated nor truncated).
    """
    recorder = env if isinstance(env, RecordEpisodes) else RecordEpisodes(env)
    recorder.label = label if label is not None else getattr(agent, "name", "agent")
    recorder.case = case
    obs, _ = recorder.reset(seed=seed, options=options)
    agent.reset()
    kept = len(recorder.episodes)
    steps = 0
    while len(recorder.episodes) == kept and (max_steps is None or steps < max_steps):
        obs, *_ = recorder.step(agent.act(obs))
        steps += 1
    if len(recorder.episodes) == kept:
        recorder._keep()
    return recorder.episodes[-1]


def save_episodes(path: str | Path, episodes: Iterable[EpisodeRecord]) -> Path:
    """Write the records as JSON (``{"episodes": [...]}``), atomically."""
    path = Path(path)
    write_atomically(path, json.dumps({"episodes": [e.to_json() for e in episodes]}))
    return path


def load_episodes(path: str | Path) -> list[EpisodeRecord]:
    """The records :func:`save_episodes` wrote."""
    data = json.loads(Path(path).read_text())
    if not isinstance(data, dict) or not isinstance(data.get("episodes"), list):
        raise ValueError(f"{str(path)!r} is not an episodes file (no 'episodes' list)")
    return [EpisodeRecord.from_json(entry) for entry in data["episodes"]]


def replay_data(episodes: Sequence[EpisodeRecord], title: str) -> dict[str, Any]:
    """What the replay page reads: each record's series as base64 float32."""
    if not episodes:
        raise ValueError("write_replay needs at least one episode")
    entries = []
    for record in episodes:
        record.check()
        entry = {"label": record.label, "case": record.case, "env_id": record.env_id,
                 "dt": record.dt, "n": record.n_steps, "terminated": record.terminated,
                 "truncated": record.truncated, "drawing": record.drawing,
                 "robot": record.robot, "summary": record.summary(),
                 "readout": record.readout, "success": record.success}
        for name in _SERIES:
            entry[name] = float32_base64(getattr(record, name))
        entries.append(entry)
    return {"title": title, "episodes": entries}


def write_replay(out_dir: str | Path, episodes: Sequence[EpisodeRecord],
                 title: str = "diffdrive-gym replay") -> list[Path]:
    """The replay page of ``episodes`` in ``out_dir``: ``index.html`` and its files
    (``REPLAY_ASSETS``, ``replay-data.js``), each written atomically. Episodes with the
    same ``case`` are shown side by side; returns the paths written."""
    from diffdrive_gym.render.web import ASSETS, layout_palette

    data = replay_data(episodes, title)
    html = (ASSETS / "replay.html").read_text().replace("{{title}}", _escape(title))
    script = ("/* Generated by diffdrive_gym.render.replay; do not edit. */\n"
              f"window.diffdriveReplay = {json.dumps(data)};\n"
              f"window.diffdriveReplay.palette = {json.dumps(layout_palette())};\n")
    return write_files(out_dir, {"index.html": html, "replay-data.js": script}, REPLAY_ASSETS)


def _escape(text: str) -> str:
    return text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")
