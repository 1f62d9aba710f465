"""The envs of the browser page as JavaScript: what ``diffdrive.js`` runs.

:func:`page_bundle` collects, for the envs the page offers (``WEB_ENVS``):

- the model for each hub-force law (:func:`diffdrive_gym.export.javascript.model_js`,
  sympy's JavaScript printer on the shared hoist/cse pipeline);
- the core's kernels (``simulate()``, the substep rule's Jacobian) and each env's compiled
  step, translated from the very module text numba compiles
  (:mod:`diffdrive_gym.export.kernel_js`), keyed by that module's content hash;
- each env's task settings (every setting it declares), term weights (``q``), names,
  reset options, observation layout (a goal env's Dict keys), readout rows, success
  codes, reference geometries (the line; for the path task the named paths of
  ``PAGE_PATHS``, made by the task's own ``check_options`` and ``new_geometry``; the goal
  task's row is made per episode by the runtime) and their drawing
  (:func:`diffdrive_gym.render.web.drawing_shapes`);
- the layout (state, parameter and slot names) the runtime indexes with.

:func:`bundle_source` writes it as ``diffdrive.register({...});`` (the page's
``diffdrive-data.js``). The agents are added by :mod:`diffdrive_zoo.web`, which builds the
whole site.
"""

from __future__ import annotations

import dataclasses
import json
import warnings
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from diffdrive_gym.render.web import (
    drawing_shapes,
    float64_base64,
    layout_palette,
    readout_rows,
    robot_shape,
)

WEB_ENVS: tuple[str, ...] = ("DiffDriveLine-v1", "DiffDriveLine-v0", "DiffDriveLineRandomized-v1",
                             "DiffDrivePath-v0", "DiffDriveParking-v0")
"""The envs the live page offers (the first is the default)."""


def page_paths() -> dict[str, Callable[[], np.ndarray]]:
    """name -> a function giving the waypoints (n, 2) m of each path the page holds (the
    reset option ``"path": name`` on the page is ``"path": page_paths()[name]()`` in
    Python)."""
    from diffdrive_gym.tasks.path import geometry as paths

    def figure_eight() -> np.ndarray:
        # start at the right lobe's tip, not at the crossing (as diffdrive_zoo.evaluate)
        eight = paths.figure_eight_waypoints()[:-1]
        tip = int(np.argmax(eight[:, 0]))
        return np.vstack([np.roll(eight, -tip, axis=0), eight[tip:tip + 1]])

    return {"figure_eight": figure_eight, "circle": lambda: paths.circle_waypoints(5.0),
            "sine_lane": paths.sine_lane_waypoints}


PAGE_PATHS: tuple[str, ...] = ("figure_eight", "circle", "sine_lane")
"""The path task's paths the page holds (the browser has no random paths)."""


def packed_row(row: np.ndarray) -> dict[str, Any]:
    """A geometry row as {length, segments}: its nonzero runs, base64 float64 (a path row
    is mostly its unused capacity)."""
    row = np.asarray(row, dtype=np.float64)
    nonzero = np.flatnonzero(row)
    segments, start = [], None
    for k, index in enumerate(nonzero):
        if start is None:
            start = index
        if k + 1 == len(nonzero) or nonzero[k + 1] > index + 8:  # short zero gaps stay in
            segments.append([int(start), float64_base64(row[start:index + 1])])
            start = None
    return {"length": len(row), "segments": segments}


# Bundle ----------------------------------------------------------------------------------

def layout_data() -> dict[str, Any]:
    """Names and rules the runtime indexes with (the model's; each env's slots are its
    module's named constants and its entry's, see :func:`engine_view`)."""
    from diffdrive_gym.export.model_header import DYNAMIC_STATES
    from diffdrive_gym.simulation import core, layout
    from diffdrive_gym.simulation.params import RobotParams
    from diffdrive_gym.tasks.line.task import LineTask

    defaults = RobotParams()
    return {
        "palette": layout_palette(),
        **layout.KERNEL_CONSTANTS,
        "state_names": list(layout.STATE_NAMES), "input_names": list(layout.INPUT_NAMES),
        "parameter_names": list(layout.PARAMETER_NAMES),
        "default_params": {name: getattr(defaults, name) for name in layout.PARAMETER_NAMES},
        "finite_only_params": ["d"],
        "hub_force_laws": list(layout.HUB_FORCE_LAWS),
        "deprecated_hub_force_laws": dict(layout.DEPRECATED_HUB_FORCE_LAWS),
        "dynamic_states": [layout.STATE_NAMES.index(name) for name in DYNAMIC_STATES],
        "stability_margin": core.STABILITY_MARGIN,
        "max_substep_search": core.MAX_SUBSTEP_SEARCH,
        "control_dt": LineTask().control_dt,
    }


def engine_view(env: Any) -> dict[str, Any]:
    """What the runtime needs of an env's engine beyond its kernel module: the settings
    row it was made with and the names of its entries, the measured quantities whose
    noise is set, the length of its quantities row and which of them are ``info`` keys,
    the step's scratch length before the model's constants, and the terms' settings
    (``q``). The one place that reads the engine's Python side (``diffdrive_gym.engine``)."""
    from diffdrive_gym.engine.assemble import term_settings_values
    from diffdrive_gym.engine.step import work_length

    inner = env.unwrapped
    batch, task = inner.batch, inner.task
    n_quantities = batch.kernels.module.N_QUANTITIES
    return {"settings": batch.settings[0].tolist(), "setting_names": list(task.setting_names()),
            "noise_quantities": list(task.noise_units()), "n_quantities": n_quantities,
            "info_quantities": [[name, k] for name, k in batch._info_slots],
            "work_length": work_length(n_quantities, 0),  # + its model's N_CONSTANTS
            "q": term_settings_values(task, batch.kernels.term_settings_index).tolist()}


def _json_value(value: Any) -> Any:
    """A setting's value as JSON: tuples as lists, mappings as objects."""
    if isinstance(value, Mapping):
        return {str(key): _json_value(item) for key, item in value.items()}
    if isinstance(value, (tuple, list)):
        return [_json_value(item) for item in value]
    return value


def _task_settings(task: Any) -> dict[str, Any]:
    """Every setting the task declares (``engine.task.setting_fields``), by field name, as
    JSON: the runtime reads the ones its reset, substeps and checks need (a tracking
    task's ``v_ref``, a goal task's ``goal_distance_range`` and tolerances). The extra
    terms (``extra_*``, term objects) are compiled into the step and not sent."""
    from diffdrive_gym.engine.settings import Items
    from diffdrive_gym.engine.task import resolved_check, setting_fields

    return {field.name: _json_value(getattr(task, field.name))
            for field, spec in setting_fields(type(task))
            if not isinstance(resolved_check(type(task), spec), Items)}


def _geometries(env: Any) -> tuple[dict[str, Any], str | None]:
    """The env's reference geometries the page holds, by name, and the default's name; a
    task whose geometry is drawn per episode from its settings or given by a reset
    option (the goal task: no ``new_geometry``) has none (the runtime makes its row)."""
    inner = env.unwrapped
    task = inner.task
    if not hasattr(task, "new_geometry"):
        return {}, None
    rng = np.random.default_rng(0)
    if "path" not in task.RESET_OPTIONS:
        options: dict[str, dict] = {"line": {}}
    else:
        makers = page_paths()
        options = {name: {"path": makers[name]()} for name in PAGE_PATHS}
    geometries = {}
    for name, option in options.items():
        row = task.new_geometry(rng, task.check_options(option))
        geometries[name] = {"packed": packed_row(row),
                            "drawing": drawing_shapes(task.shapes(row))}
    return geometries, next(iter(geometries))


def observation_layout(env: Any) -> list[list[Any]] | None:
    """None for a Box observation; for a Dict one (a goal env) its keys in the order of
    ``env.observation_space`` (Gymnasium's sorted keys, which is the order
    ``FlattenObservation`` concatenates them in), each ``[key, start, stop]``: its slice
    of the compiled step's observation row."""
    groups = env.unwrapped.task.observation_groups()
    if groups is None:
        return None
    return [[key, groups[key].start, groups[key].stop] for key in env.observation_space.spaces]


@dataclasses.dataclass
class PageBundle:
    """What the page's ``diffdrive-data.js`` registers (see :func:`bundle_source`).

    Attributes:
        layout: :func:`layout_data`.
        models: hub-force law -> model JavaScript (an expression).
        core: law -> the core module's ``function (model) {...}``.
        kernels: module key -> an env step's ``function (model) {...}``.
        envs: env id -> its settings, names and geometries.
    """

    layout: dict[str, Any]
    models: dict[str, str]
    core: dict[str, str]
    kernels: dict[str, str]
    envs: dict[str, dict[str, Any]]


def env_spec(env_id: str, kernels: dict[str, str]) -> dict[str, Any]:
    """One env's entry of the bundle; its translated step modules are added to ``kernels``."""
    import gymnasium as gym

    from diffdrive_gym.engine.assemble import task_module_path
    from diffdrive_gym.export.javascript import task_kernels_js
    from diffdrive_gym.simulation.layout import HUB_FORCE_LAWS

    with warnings.catch_warnings():  # the page offers the v0 ids on purpose
        warnings.simplefilter("ignore", DeprecationWarning)
        env = gym.make(env_id)
    inner = env.unwrapped
    task = inner.task
    keys = {}
    for law in HUB_FORCE_LAWS:
        key = task_module_path(task, law).stem
        if key not in kernels:
            kernels[key] = task_kernels_js(task, law).source
        keys[law] = key
    geometries, default = _geometries(env)
    spec = {
        "id": env_id, "task_class": type(task).__name__, "agent_family": type(task).__name__,
        "reference": task.geometry.name, "geometry_length": task.geometry.length,
        "max_episode_steps": env.spec.max_episode_steps,
        "kernels": keys, "task": _task_settings(task), **engine_view(env),
        "observation_names": list(inner.observation_names),
        "reward_names": list(inner.reward_names),
        "termination_reasons": list(inner.termination_reasons),
        "reset_options": list(task.RESET_OPTIONS), "geometries": geometries,
        "default_geometry": default, "robot": robot_shape(inner.params),
        "observation_groups": observation_layout(env), "readout": readout_rows(task),
        "success_codes": [int(code) for code in inner.batch.kernels.success_codes],
    }
    env.close()
    return spec


def page_bundle(env_ids: Sequence[str] = WEB_ENVS) -> PageBundle:
    """The models, kernels and envs of the page (needs sympy for the model's printing)."""
    from diffdrive_gym.export.javascript import core_kernels_js, model_js
    from diffdrive_gym.simulation.layout import HUB_FORCE_LAWS

    kernels: dict[str, str] = {}
    envs = {env_id: env_spec(env_id, kernels) for env_id in env_ids}
    return PageBundle(layout_data(), {law: model_js(law) for law in HUB_FORCE_LAWS},
                      {law: core_kernels_js(law).source for law in HUB_FORCE_LAWS},
                      kernels, envs)


def _code_object(entries: Mapping[str, str]) -> str:
    return "{\n" + ",\n".join(f"{json.dumps(key)}: {code}" for key, code in entries.items()) \
        + "\n}"


def bundle_source(bundle: PageBundle) -> str:
    """``diffdrive.register({...});``: the bundle as JavaScript (data as JSON, code as is)."""
    return ("/* Generated by diffdrive_gym.export.web; do not edit. */\n"
            "diffdrive.register({\n"
            f"layout: {json.dumps(bundle.layout)},\n"
            f"models: {_code_object(bundle.models)},\n"
            f"core: {_code_object(bundle.core)},\n"
            f"kernels: {_code_object(bundle.kernels)},\n"
            f"envs: {json.dumps(bundle.envs)}\n"
            "});\n")


