"""The natively batched env: one compiled call steps every robot, with Gymnasium 1.x's
``VectorEnv`` contract (autoreset modes, info masks, per-env frames, attributes)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from diffdrive_gym.engine.task import Task
from diffdrive_gym.envs.base import TaskEnvMixin, as_action_array, check_render_mode, check_seed
from diffdrive_gym.simulation.params import RobotParams
from diffdrive_gym.validation import positive_integer

RENDER_ENVS = ("all", "first")


def _masked(info: dict[str, Any], mask: np.ndarray) -> dict[str, Any]:
    """Gymnasium's vector info layout (``VectorEnv._add_info``): each key beside a boolean
    ``_key`` mask, values zero (None in object arrays) where the mask is False."""
    out: dict[str, Any] = {}
    everywhere = bool(mask.all())
    for key, value in info.items():
        if isinstance(value, dict):
            value = _masked(value, mask)
        elif not everywhere:
            value[~mask] = None if value.dtype == object else 0
        out[key] = value
        out[f"_{key}"] = mask.copy()
    return out


class DiffDriveVectorEnv(TaskEnvMixin, VectorEnv):
    """``num_envs`` robots on one task, stepped together in one compiled call.

    Same MDP, arguments and info keys as the single env, with every info value an array
    with a leading ``num_envs`` axis and its ``_key`` mask, plus:

    Args:
        num_envs: number of robots, >= 1.
        max_episode_steps: the vector env truncates by itself (default: the task's
            ``MAX_EPISODE_STEPS``, as its registered ids; 400: 20 s for line and path);
            ``truncated`` is set at the limit even when the episode also terminated on
            that step, as ``TimeLimit`` does.
        autoreset_mode: ``AutoresetMode`` or its value. NEXT_STEP (default): the step
            after an episode ends returns the new episode's first observation, reward 0,
            terminated = truncated = False, and that env's action is neither applied nor
            validated. SAME_STEP: the new episode starts in the step that ended the old
            one; ``info["final_obs"]`` and ``info["final_info"]`` (with their masks) hold
            the last observation and info. DISABLED: ended envs must be reset with
            ``reset(options={"reset_mask": mask})`` before they are stepped again.
        render_envs: "all" (``render()`` returns one frame per env, a tuple, as
            Gymnasium's vector envs do) or "first" (a tuple of env 0's frame only,
            faster). "human" shows the frames tiled in one window.

    Seeding: ``reset(seed=s)`` gives env i the generator of the single env's
    ``reset(seed=s + i)`` (a list of seeds is also accepted), so env i reproduces a
    single env seeded s + i step for step. ``options``: one dict for all envs or a list
    of ``num_envs`` dicts, and ``"reset_mask"`` to reset only some envs.
    ``get_attr``, ``set_attr`` and ``call`` behave as in ``SyncVectorEnv``; task
    settings are shared by the batch, so ``set_attr`` takes one value for all envs (a
    list of equal values is accepted).
    """

    metadata = {"render_modes": ["rgb_array", "human"], "render_fps": 20,
                "autoreset_mode": AutoresetMode.NEXT_STEP}
    _window = None

    def __init__(self, num_envs: int, task: Task | None = None,
                 params: RobotParams | dict | None = None, hub_force: str = "wheel",
                 max_episode_steps: int | None = None,
                 autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
                 render_mode: str | None = None, render_envs: str = "all",
                 **task_settings: Any) -> None:
        self.num_envs = positive_integer("num_envs", num_envs)
        if max_episode_steps is None:
            max_episode_steps = (task or self.task_class or Task).MAX_EPISODE_STEPS
        self.max_episode_steps = positive_integer("max_episode_steps", max_episode_steps)
        try:
            self.autoreset_mode = AutoresetMode(autoreset_mode)
        except ValueError:
            raise ValueError(f"autoreset_mode must be one of "
                             f"{[m.value for m in AutoresetMode]}, got {autoreset_mode!r}") \
                from None
        if render_envs not in RENDER_ENVS:
            raise ValueError(f"render_envs must be one of {RENDER_ENVS}, got {render_envs!r}")
        self.render_envs = render_envs
        self.render_mode = check_render_mode(render_mode)
        self._make_batch(self.num_envs, task, params, hub_force, task_settings)
        self.metadata = {**self.metadata, "render_fps": 1.0 / self.task.control_dt,
                         "autoreset_mode": self.autoreset_mode}
        self.single_action_space, self.single_observation_space = self._single_spaces()
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self._rngs = [seeding.np_random()[0] for _ in range(self.num_envs)]
        self._ended = np.zeros(self.num_envs, dtype=bool)
        self._all_true = np.ones(self.num_envs, dtype=bool)
        self._window = None

    # Episodes ------------------------------------------------------------------------------

    def reset(self, *, seed: int | Sequence[int | None] | None = None,
              options: dict[str, Any] | Sequence[dict[str, Any]] | None = None,
              ) -> tuple[np.ndarray, dict[str, Any]]:
        """Start new episodes: observations float32 (num_envs, n_obs) (a dict of such
        arrays for a goal env: ``batch_space`` of its Dict) and the infos.

        ``seed``: an int s (env i gets s + i), or one int or None per env. ``options``:
        one dict for every env or a list of ``num_envs`` dicts (the task's reset options);
        ``{"reset_mask": mask}`` (bool (num_envs,)) resets only those envs. Infos are
        arrays with a leading ``num_envs`` axis, each beside its ``_key`` mask.
        """
        n = self.num_envs
        mask = self._all_true
        if isinstance(options, dict) and "reset_mask" in options:
            options = dict(options)
            mask = np.asarray(options.pop("reset_mask"))
            if mask.shape != (n,) or mask.dtype != np.bool_ or not mask.any():
                raise ValueError(f"options['reset_mask'] must be a bool array of shape ({n},) "
                                 f"with at least one True, got {mask!r}")
        if isinstance(options, (list, tuple)):
            if len(options) != n:
                raise ValueError(f"options must be a dict or a list of {n} dicts, "
                                 f"got a list of {len(options)}")
            checked = [self.task.check_options(o) for o in options]
        else:
            checked = [self.task.check_options(options)] * n
        if seed is not None:
            if isinstance(seed, (list, tuple, np.ndarray)):
                seeds = [check_seed(f"seed[{j}]", s) for j, s in enumerate(seed)]
                if len(seeds) != n:
                    raise ValueError(f"seed must be an int or {n} ints, got {seed!r}")
            else:
                first = check_seed("seed", seed)
                seeds = [first + i for i in range(n)]
            for j in np.flatnonzero(mask):
                if seeds[j] is not None:
                    self._rngs[j] = seeding.np_random(seeds[j])[0]
            if seeds[0] is not None and mask[0]:
                self._np_random, self._np_random_seed = self._rngs[0], seeds[0]
        rows = np.flatnonzero(mask).astype(np.int64)
        for j in rows:
            self.batch.reset_row(j, self._rngs[j], checked[j])
        self.batch.observe(rows)
        self._ended[rows] = False
        self._forget_trails(rows)
        return self._observation(slice(None)), self._infos(mask)

    def step(self, actions: Any
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """Step every env with ``actions`` (num_envs, 2) in [-1, 1] (clipped).

        Returns observations (as :meth:`reset`'s), rewards float64 (num_envs,),
        terminated and truncated bool (num_envs,) and the infos (arrays with ``_key``
        masks); ended envs restart as ``autoreset_mode`` says.
        """
        batch = self.batch
        actions = as_action_array(actions, (self.num_envs, 2))
        restarting = np.flatnonzero(self._ended)
        if self.autoreset_mode is AutoresetMode.DISABLED and restarting.size:
            raise ValueError(f"envs {restarting.tolist()} ended; with autoreset_mode DISABLED "
                             "reset them with reset(options={'reset_mask': mask}) first")
        if self.autoreset_mode is AutoresetMode.NEXT_STEP and restarting.size:
            batch.step(actions, ~self._ended)
        else:
            batch.step(actions)
        terminated = batch.status != 0
        truncated = batch.elapsed >= self.max_episode_steps
        reward = batch.reward.copy()
        if restarting.size:  # NEXT_STEP: these envs start their new episode now
            self.restart(restarting)
            reward[restarting] = 0.0
            terminated[restarting] = False
            truncated[restarting] = False
        ended = terminated | truncated
        if self.autoreset_mode is AutoresetMode.SAME_STEP and ended.any():
            done = np.flatnonzero(ended)
            final_obs = np.empty(self.num_envs, dtype=object)
            for j in done:
                final_obs[j] = self._observation(int(j))
            final = {"final_obs": final_obs, "final_info": batch.infos(slice(None))}
            self.restart(done)
            infos = {**self._infos(self._all_true), **_masked(final, ended)}
            return self._observation(slice(None)), reward, terminated, truncated, infos
        self._ended = ended
        return (self._observation(slice(None)), reward, terminated, truncated,
                self._infos(self._all_true))

    def restart(self, rows: np.ndarray) -> None:
        """Start new episodes now for the envs in ``rows`` (int64 indices), from their own
        generators; their observations are updated in place."""
        rows = np.asarray(rows, dtype=np.int64)
        for j in rows:
            self.batch.reset_row(j, self._rngs[j], {})
        self.batch.observe(rows)
        self._ended[rows] = False
        self._forget_trails(rows)

    def _infos(self, mask: np.ndarray) -> dict[str, Any]:
        return _masked(self.batch.infos(slice(None)), mask)

    # Attributes ------------------------------------------------------------------------------

    def get_attr(self, name: str) -> tuple[Any, ...]:
        """The attribute ``name`` of every env: a task setting per env, else the batch's
        attribute once per env."""
        if name in self.task.EPISODE_SETTINGS:
            return tuple(getattr(task, name) for task in self.batch.tasks)
        value = getattr(self, name)
        return tuple(value for _ in range(self.num_envs))

    def set_attr(self, name: str, values: Any) -> None:
        """Set ``name``: one value for every env, or a list/tuple of num_envs values, one
        per env (as ``SyncVectorEnv`` reads it). Task settings (``task.EPISODE_SETTINGS``)
        may differ per env; other attributes take one value."""
        if not isinstance(values, (list, tuple)):
            setattr(self, name, values)
            return
        if len(values) != self.num_envs:
            raise ValueError(f"values must be one value or a list of {self.num_envs}, "
                             f"got {len(values)}")
        if name in self.task.EPISODE_SETTINGS:
            groups: list[tuple[Any, list[int]]] = []  # envs given equal values, together
            for j, value in enumerate(values):
                for given, rows in groups:
                    if np.array_equal(np.asarray(given, dtype=object),
                                      np.asarray(value, dtype=object)):
                        rows.append(j)
                        break
                else:
                    groups.append((value, [j]))
            for value, rows in groups:
                self.set_task(rows=rows, **{name: value})
            return
        if any(value is not values[0] and value != values[0] for value in values[1:]):
            raise ValueError(f"{name} is shared by the batch: pass one value")
        setattr(self, name, values[0])

    def set_task(self, rows: Any = None, **changes: Any) -> None:
        """Change task settings (``task.EPISODE_SETTINGS``) of the envs in ``rows``
        (default all)."""
        self.batch.set_task(rows, **changes)

    def call(self, name: str, *args: Any, **kwargs: Any) -> tuple[Any, ...]:
        """One result per env, as ``SyncVectorEnv.call``: ``render`` gives each env's frame,
        a task setting each env's value; another method is called once for the batch (or
        an attribute read) and its result repeated per env."""
        if name == "render":
            return self.render()
        if name in self.task.EPISODE_SETTINGS and not args and not kwargs:
            return self.get_attr(name)
        attribute = getattr(self, name)
        result = attribute(*args, **kwargs) if callable(attribute) else attribute
        return tuple(result for _ in range(self.num_envs))

    # Rendering --------------------------------------------------------------------------------

    def render(self) -> tuple[np.ndarray, ...] | None:
        """"rgb_array": one uint8 (height, width, 3) frame per env (env 0's only with
        ``render_envs="first"``); "human": the frames tiled in a window, None."""
        if self.render_mode is None:
            self._warn_no_render_mode()
            return None
        rows = range(self.num_envs) if self.render_envs == "all" else range(1)
        frames = tuple(self._draw(j, "rgb_array") for j in rows)
        if self.render_mode == "human":
            from diffdrive_gym.render import Window, tile_frames

            if self._window is None:
                self._window = Window(self.metadata["render_fps"])
            columns = int(np.ceil(np.sqrt(len(frames))))
            self._window.show(tile_frames(frames, columns, gap=2))
            return None
        return frames

    def __getstate__(self) -> dict[str, Any]:
        state = super().__getstate__()
        state["_window"] = None
        return state

    def close_extras(self, **kwargs: Any) -> None:
        """Close the renderers and the window (``close()`` calls this)."""
        self._close_renderers()
        if self._window is not None:
            self._window.close()
            self._window = None
