"""The model's kernel source, ``constants(p, c)`` and ``rhs(s, v, c, out)``: derived with
sympy once per model, then read, never re-derived.

:func:`model_source` returns the source for a hub-force law from, in order: this
process's memory; the disk cache (:func:`diffdrive_gym.cache.cache_dir`); the sources
shipped with the package (``derived/<law>_<key>.txt``, package data); or, when none
matches, a fresh derivation (:func:`kernel_source`: ``model.derive`` and sympy's CSE,
seconds), written to the disk cache. Every copy is named by :func:`model_key`, the hash
of everything that decides the text (the law, the sources of ``model.py``, ``layout.py``
and this module, and the sympy version), so a changed model or another sympy never
reads a stale copy. Kernel modules built from it (:mod:`~diffdrive_gym.simulation.codegen`)
need no sympy at all when a copy matches: a fresh install's first ``gym.make`` skips the
derivation.

The shipped copies are written by ``python scripts/derive_model.py`` (:func:`ship`), after
a change to the model, the layout or this module: ``tests/test_model_source.py`` fails
until they match a fresh derivation.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
from pathlib import Path

from diffdrive_gym import cache
from diffdrive_gym.simulation.layout import (
    HUB_FORCE_LAWS,
    INPUT_NAMES,
    KERNEL_CONSTANTS,
    PARAMETER_NAMES,
    STATE_NAMES,
    check_hub_force,
)

_HERE = Path(__file__).resolve().parent
SHIPPED_DIR = _HERE / "derived"
"""Package data: the derived sources of the shipped model, one file per law."""
_KEY_SOURCES = (_HERE / "model.py", _HERE / "layout.py", Path(__file__).resolve())
_N_CONSTANTS_PREFIX = "# N_CONSTANTS = "
_memory: dict[str, tuple[str, int]] = {}


def model_key(hub_force: str) -> str:
    """A 20-hex-digit hash of what decides the derived source of ``hub_force``.

    Unlike :func:`diffdrive_gym.cache.content_key` it leaves out the Python version: the
    text does not depend on it, and the shipped copies serve every interpreter.
    """
    digest = hashlib.sha256()
    for part in (check_hub_force(hub_force), cache.distribution_version("sympy"),
                 *cache.source_of(*_KEY_SOURCES)):
        digest.update(part if isinstance(part, bytes) else part.encode())
        digest.update(b"\0")
    return digest.hexdigest()[:20]


def _file_name(hub_force: str) -> str:
    return f"model_{hub_force}_{model_key(hub_force)}.txt"


def _parse(payload: bytes) -> tuple[str, int] | None:
    text = payload.decode()
    first, _, source = text.partition("\n")
    if not first.startswith(_N_CONSTANTS_PREFIX):
        return None
    return source, int(first[len(_N_CONSTANTS_PREFIX):])


def _serialise(source: str, n_constants: int) -> bytes:
    return f"{_N_CONSTANTS_PREFIX}{n_constants}\n{source}".encode()


def model_source(hub_force: str) -> tuple[str, int]:
    """The source of ``constants`` and ``rhs`` for ``hub_force`` and len(c) (see the
    module docstring for where it comes from)."""
    hub_force = check_hub_force(hub_force)
    if hub_force in _memory:
        return _memory[hub_force]
    name = _file_name(hub_force)
    found = None
    for path in (cache.cache_dir() / name, SHIPPED_DIR / name):
        payload = cache.read_checksummed(path)
        found = _parse(payload) if payload is not None else None
        if found is not None:
            break
    if found is None:
        found = kernel_source(hub_force)
        cache.write_checksummed(cache.cache_dir() / name, _serialise(*found))
    _memory[hub_force] = found
    return found


def ship(directory: Path = SHIPPED_DIR) -> list[Path]:
    """Derive every law's source afresh and write it to ``directory`` (the package's
    copies by default), removing copies under other keys; the written paths."""
    directory.mkdir(parents=True, exist_ok=True)
    written = []
    for hub_force in HUB_FORCE_LAWS:
        path = directory / _file_name(hub_force)
        cache.write_checksummed(path, _serialise(*kernel_source(hub_force)))
        for stale in directory.glob(f"model_{hub_force}_*.txt"):
            if stale != path:
                stale.unlink()
        written.append(path)
    return written


def _index_name(prefix: str, index: int) -> str:
    """The layout's named constant for slot ``index`` of the vector with ``prefix``."""
    return next(name for name, value in KERNEL_CONSTANTS.items()
                if name.startswith(prefix) and value == index)


def _hoist_constants(expr, parameters: frozenset, table: dict):
    """Replace every parameter-only subexpression of ``expr`` with a symbol from ``table``.

    Sums and products are split into their parameter-only and state-dependent factors,
    so that e.g. K1*4*w**2*i1 becomes k3*i1 with k3 = 4*K1*w**2 computed once per robot.
    """
    import sympy as sp

    def constant(part):
        if part.is_Number or part in parameters:
            return part
        if part not in table:
            table[part] = sp.Symbol(f"k{len(table)}")
        return table[part]

    if expr.is_Atom:
        return expr
    if expr.free_symbols <= parameters:
        return constant(expr)
    if isinstance(expr, (sp.Add, sp.Mul)):
        fixed = [a for a in expr.args if a.free_symbols <= parameters]
        varying = [_hoist_constants(a, parameters, table) for a in expr.args
                   if not a.free_symbols <= parameters]
        if fixed:
            varying.insert(0, constant(expr.func(*fixed)))
        return expr.func(*varying, evaluate=False)
    return expr.func(*[_hoist_constants(a, parameters, table) for a in expr.args])


@dataclasses.dataclass(frozen=True)
class ModelCode:
    """The model's right-hand side prepared once for every printer (numba, C, JavaScript).

    Every parameter-only subexpression is hoisted into a per-robot constants vector ``c``
    (``_hoist_constants``); the hoisted expressions and the state-dependent rest are
    each common-subexpression eliminated (``sympy.cse``). A printer writes two functions:

    - constants(p, c): the parameters (``layout.PARAMETER_NAMES``), then
      ``constant_subs`` (a<n> = ...), then c[k] = ``constant_values[k]`` for the hoisted
      symbols ``hoisted[k]`` (k<n>), then c[len(hoisted) + k] = ``passed[k]``;
    - rhs(s, v, c, out): the states and inputs, the ``constant_symbols`` from c, then
      ``subs`` (e<n> = ...), then out[k] = ``derivatives[k]`` in state order.

    Attributes:
        states, inputs, parameters: the model's symbols in layout order.
        constant_subs, constant_values, hoisted, passed, subs, derivatives: as above.
    """

    states: tuple
    inputs: tuple
    parameters: tuple
    constant_subs: tuple
    constant_values: tuple
    hoisted: tuple
    passed: tuple
    subs: tuple
    derivatives: tuple

    @property
    def constant_symbols(self) -> tuple:
        """The symbols held in c, in order: the hoisted ones, then the passed parameters."""
        return (*self.hoisted, *self.passed)

    @property
    def n_constants(self) -> int:
        """Length of the constants vector c."""
        return len(self.constant_symbols)

    @property
    def rhs_symbols(self) -> set:
        """The symbols the state-dependent part reads."""
        return set().union(*(e.free_symbols for e in [*self.derivatives,
                                                      *(e for _, e in self.subs)]))

    @property
    def constants_symbols(self) -> set:
        """The parameter symbols the constants part reads."""
        return set().union(*(e.free_symbols for e in [*self.constant_values,
                                                      *(e for _, e in self.constant_subs)]),
                           set(self.passed))


@functools.lru_cache(maxsize=4)
def model_code(hub_force: str) -> ModelCode:
    """Hoist and cse the model's right-hand side for ``hub_force`` (imports sympy): the one
    sympy -> code pipeline behind the numba kernels, the C header and the JavaScript."""
    import sympy as sp

    from diffdrive_gym.simulation.model import derive

    model = derive(check_hub_force(hub_force))
    parameters = frozenset(model.parameters)
    table: dict = {}
    hoisted = [_hoist_constants(e, parameters, table) for e in model.rhs]
    const_subs, const_exprs = sp.cse(list(table), symbols=sp.numbered_symbols("a"))
    subs, reduced = sp.cse(hoisted, symbols=sp.numbered_symbols("e"))
    # Parameters that the state-dependent part uses as they are ride along in c.
    used = set().union(*(e.free_symbols for e in [*reduced, *(e for _, e in subs)]))
    passed = sorted(used & parameters, key=model.parameters.index)
    return ModelCode(tuple(model.states), tuple(model.inputs), tuple(model.parameters),
                     tuple(const_subs), tuple(const_exprs), tuple(table.values()),
                     tuple(passed), tuple(subs), tuple(reduced))


@dataclasses.dataclass(frozen=True)
class PrintedModel:
    """:class:`ModelCode` printed by one sympy printer: what every target's two functions
    hold, leaving only the syntax (declarations, array names) to the target.

    Attributes:
        parameters: (name, index in p) the constants function reads.
        constant_subs: (a<n>, printed expression).
        constants: (index in c, printed value, what it holds: "k<n>" or the parameter).
        states, inputs: (name, index in s / v) the rhs reads.
        loaded: (symbol, index in c) the rhs reads from c.
        subs: (e<n>, printed expression).
        derivatives: (state index, printed expression), in state order.
        n_hoisted, n_constants: hoisted symbols, length of c.
    """

    parameters: tuple[tuple[str, int], ...]
    constant_subs: tuple[tuple[str, str], ...]
    constants: tuple[tuple[int, str, str], ...]
    states: tuple[tuple[str, int], ...]
    inputs: tuple[tuple[str, int], ...]
    loaded: tuple[tuple[str, int], ...]
    subs: tuple[tuple[str, str], ...]
    derivatives: tuple[tuple[int, str], ...]
    n_hoisted: int
    n_constants: int


def printed_model(hub_force: str, printer, only_used: bool) -> PrintedModel:
    """The model for ``hub_force`` printed by ``printer`` (a sympy code printer); with
    ``only_used``, the inputs each function does not read are left out."""
    code = model_code(hub_force)
    rhs_used, constants_used = code.rhs_symbols, code.constants_symbols

    def keep(symbol, used: set) -> bool:
        return not only_used or symbol in used

    n_hoisted = len(code.hoisted)
    return PrintedModel(
        parameters=tuple((name, k) for k, (name, symbol) in enumerate(
            zip(PARAMETER_NAMES, code.parameters, strict=True)) if keep(symbol, constants_used)),
        constant_subs=tuple((str(a), printer.doprint(e)) for a, e in code.constant_subs),
        constants=(*((k, printer.doprint(e), str(symbol)) for k, (e, symbol) in enumerate(
            zip(code.constant_values, code.hoisted, strict=True))),
            *((n_hoisted + k, str(symbol), f"{symbol} as it is")
              for k, symbol in enumerate(code.passed))),
        states=tuple((name, k) for k, (name, symbol) in enumerate(
            zip(STATE_NAMES, code.states, strict=True)) if keep(symbol, rhs_used)),
        inputs=tuple((name, k) for k, (name, symbol) in enumerate(
            zip(INPUT_NAMES, code.inputs, strict=True)) if keep(symbol, rhs_used)),
        loaded=tuple((str(symbol), k) for k, symbol in enumerate(code.constant_symbols)
                     if keep(symbol, rhs_used)),
        subs=tuple((str(e_k), printer.doprint(e)) for e_k, e in code.subs),
        derivatives=tuple((k, printer.doprint(e)) for k, e in enumerate(code.derivatives)),
        n_hoisted=n_hoisted, n_constants=code.n_constants)


def kernel_source(hub_force: str) -> tuple[str, int]:
    """Python source of ``constants(p, c)`` and ``rhs(s, v, c, out)``, and len(c).

    ``constants`` evaluates every parameter-only subexpression of the model once per
    robot; ``rhs`` evaluates the rest (common-subexpression eliminated) at each call.
    Shapes: p (11,) parameters, c (n_constants,), s (9,) state, v (2,) volts,
    out (9,) written with the state derivative.
    """
    from sympy.printing.pycode import PythonCodePrinter

    m = printed_model(hub_force, PythonCodePrinter({"fully_qualified_modules": True}), False)
    lines = ["@kernel()", "def constants(p, c):"]
    lines += [f"    {name} = p[{_index_name('P_', k)}]" for name, k in m.parameters]
    lines += [f"    {symbol} = {text}" for symbol, text in m.constant_subs]
    lines += [f"    c[{k}] = {text}" for k, text, _ in m.constants]
    lines += ["", "", "@kernel()", "def rhs(s, v, c, out):"]
    lines += [f"    {name} = s[{_index_name('S_', k)}]" for name, k in m.states]
    lines += [f"    {name} = v[{_index_name('V_', k)}]" for name, k in m.inputs]
    lines += [f"    {symbol} = c[{k}]" for symbol, k in m.loaded]
    lines += [f"    {symbol} = {text}" for symbol, text in m.subs]
    lines += [f"    out[{_index_name('S_', k)}] = {text}" for k, text in m.derivatives]
    return "\n".join(lines) + "\n", m.n_constants
