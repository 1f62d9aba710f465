"""Translate a generated kernel module (plain Python for numba) into JavaScript.

The env's compiled step is one Python module that :mod:`diffdrive_gym.simulation.codegen`
assembles from the model, the core's RK4 and the engine's step with the task's terms
(``codegen.module_text``). :func:`translate_module` turns that very text into one
JavaScript function ``function (model) { ... return {...}; }`` whose result holds every
kernel by name, so the browser runs the env's own terms, sensors, noise generator and
latency queue, not a copy written by hand. The model's ``constants`` and ``rhs`` are
not translated: the caller passes them in (``model``), printed from the same sympy
expressions by sympy's JavaScript printer (:mod:`diffdrive_gym.export.javascript`).

Kernels are written in a small subset of Python (the one numba compiles in nopython
mode, as the kernels use it); anything outside it raises ValueError naming the
construct and the line, so a new kernel either translates or fails loudly:

- numbers are JavaScript numbers (float64; int64 values stay below 2**53); ``uint64``
  scalars and arrays (the splitmix64 noise generator) are BigInt and BigUint64Array,
  with wrap-around arithmetic (``BigInt.asUintN(64, ...)``);
- arrays: a 1-D array is a typed array (Float64Array, Float32Array, ...), a 2-D array
  a JavaScript array of row views into one buffer with a ``cols`` property (see
  ``JS_RUNTIME``); ``a[i, k]`` is ``a[i][k]``, ``a[i]`` of a 2-D array its row,
  ``a[lo:hi]`` a view (``subarray``), ``a[:] = b`` / ``a[i, :] = x`` copy or fill;
- ``math`` functions map to ``Math``; ``int`` truncates; ``%`` and ``//`` keep Python's
  floor semantics; ``min``, ``max``, ``abs``, ``float``, ``range``, ``len``,
  ``np.empty``/``np.zeros`` (1-D or 2-D float64), ``np.uint64``, ``np.float32``,
  ``.copy()``, ``.reshape((rows, cols))`` and ``.shape[k]``.

Types are inferred from the entry points' numba signatures (``@kernel("void(...)")``)
and propagated through the calls: a helper's parameters take the types its callers pass.
"""

from __future__ import annotations

import ast
import dataclasses
import re
from collections.abc import Iterable

_MODEL_FUNCTIONS = frozenset({"constants", "rhs"})
"""The model's functions: printed by sympy's JavaScript printer and passed in."""
_SKIPPED_FUNCTIONS = frozenset({"kernel", *_MODEL_FUNCTIONS})
"""Module-level functions not translated: the decorator, and the model."""

_MATH = {
    "sqrt": "Math.sqrt", "exp": "Math.exp", "log": "Math.log", "sin": "Math.sin",
    "cos": "Math.cos", "tan": "Math.tan", "atan2": "Math.atan2", "atan": "Math.atan",
    "asin": "Math.asin", "acos": "Math.acos", "tanh": "Math.tanh", "sinh": "Math.sinh",
    "cosh": "Math.cosh", "expm1": "Math.expm1", "log1p": "Math.log1p", "hypot": "Math.hypot",
    "floor": "Math.floor", "ceil": "Math.ceil", "fabs": "Math.abs", "log10": "Math.log10",
    "log2": "Math.log2", "isfinite": "Number.isFinite", "isnan": "Number.isNaN",
    "trunc": "Math.trunc",
}
_MATH_CONSTANTS = {"pi": "Math.PI", "inf": "Infinity", "e": "Math.E", "nan": "NaN"}
_DTYPES = {"float64": "f64", "float32": "f32", "uint64": "u64", "int64": "i64",
           "boolean": "bool", "bool": "bool", "int32": "i64"}
_BINARY = {ast.Add: "+", ast.Sub: "-", ast.Mult: "*", ast.Div: "/", ast.BitXor: "^",
           ast.BitAnd: "&", ast.BitOr: "|", ast.RShift: ">>", ast.LShift: "<<"}
_WRAPPING = (ast.Add, ast.Sub, ast.Mult, ast.LShift)
"""uint64 operations that can leave [0, 2**64) and need BigInt.asUintN(64, ...)."""
_COMPARE = {ast.Lt: "<", ast.LtE: "<=", ast.Gt: ">", ast.GtE: ">=", ast.Eq: "==",
            ast.NotEq: "!="}

JS_RUNTIME = r"""
function __mod(a, b) {  // Python's a % b (the result has the sign of b)
    const m = a % b;
    return (m !== 0 && (m < 0) !== (b < 0)) ? m + b : m;
}
function __rows(data, n, cols) {  // a 2-D array: n row views of cols entries into data
    const rows = new Array(n);
    for (let i = 0; i < n; i++) rows[i] = data.subarray(i * cols, (i + 1) * cols);
    rows.cols = cols;
    rows.data = data;
    return rows;
}
function __matrix(n, cols) { return __rows(new Float64Array(n * cols), n, cols); }
function __copy(a) {
    if (!Array.isArray(a)) return a.slice();
    return __rows(a.data.slice(), a.length, a.cols);
}
"""
"""Helpers every translated module uses (``__rows`` also builds the 2-D arrays passed in)."""


@dataclasses.dataclass(frozen=True)
class Scalar:
    """A scalar: ``kind`` "num" (float64 / int64 / bool: a JS number) or "u64" (BigInt)."""

    kind: str = "num"


@dataclasses.dataclass(frozen=True)
class Array:
    """An array of ``ndim`` (1 or 2) dimensions and element ``dtype`` (see ``_DTYPES``)."""

    ndim: int
    dtype: str = "f64"

    def element(self) -> Scalar:
        return Scalar("u64" if self.dtype == "u64" else "num")


NUM, U64 = Scalar("num"), Scalar("u64")


class TranslationError(ValueError):
    """A construct outside the kernels' subset of Python."""


def parse_signature(signature: str) -> list[Scalar | Array]:
    """The argument types of a numba signature such as ``"void(float64[:, ::1], int64)"``."""
    inner = signature[signature.index("(") + 1:signature.rindex(")")]
    arguments, depth, current = [], 0, ""
    for ch in inner:
        depth += ch == "["
        depth -= ch == "]"
        if ch == "," and depth == 0:
            arguments.append(current.strip())
            current = ""
        else:
            current += ch
    if current.strip():
        arguments.append(current.strip())
    types: list[Scalar | Array] = []
    for argument in arguments:
        match = re.fullmatch(r"(\w+)(\[(.*)\])?", argument)
        if match is None or match.group(1) not in _DTYPES:
            raise TranslationError(f"unsupported type {argument!r} in signature {signature!r}")
        dtype = _DTYPES[match.group(1)]
        if match.group(2):
            types.append(Array(match.group(3).count(":") - match.group(3).count("::"), dtype))
        else:
            types.append(U64 if dtype == "u64" else NUM)
    return types


def _signature_of(function: ast.FunctionDef) -> str | None:
    """The numba signature in ``@kernel("...")``, or None for a helper (``@kernel()``)."""
    for decorator in function.decorator_list:
        if (isinstance(decorator, ast.Call) and isinstance(decorator.func, ast.Name)
                and decorator.func.id == "kernel" and decorator.args):
            argument = decorator.args[0]
            if isinstance(argument, ast.Constant) and isinstance(argument.value, str):
                return argument.value
    return None


def _assigned_names(body: Iterable[ast.stmt]) -> list[str]:
    """Every name a function body binds (its locals), in order of first binding."""
    names: dict[str, None] = {}

    def targets(node: ast.expr) -> None:
        if isinstance(node, ast.Name):
            names.setdefault(node.id)
        elif isinstance(node, (ast.Tuple, ast.List)):
            for element in node.elts:
                targets(element)

    for node in (n for statement in body for n in ast.walk(statement)):
        if isinstance(node, ast.Assign):
            for target in node.targets:
                targets(target)
        elif isinstance(node, (ast.AugAssign, ast.AnnAssign)):
            targets(node.target)
        elif isinstance(node, ast.For):
            targets(node.target)
    return list(names)


class _Inference:
    """Types of every function's parameters and locals, propagated from the entry points."""

    def __init__(self, functions: dict[str, ast.FunctionDef], aliases: dict[str, str],
                 constants: Iterable[str]) -> None:
        self.functions = functions
        self.aliases = aliases
        self.names = frozenset([*constants, *functions, *aliases, *_MODEL_FUNCTIONS,
                                "True", "False"])
        self.params: dict[str, list] = {name: [None] * len(f.args.args)
                                        for name, f in functions.items()}
        self.locals: dict[str, dict[str, Scalar | Array]] = {name: {} for name in functions}
        self.returns: dict[str, Scalar] = {name: NUM for name in functions}
        for name, function in functions.items():
            signature = _signature_of(function)
            if signature is not None:
                types = parse_signature(signature)
                if len(types) != len(function.args.args):
                    raise TranslationError(f"{name}: the signature has {len(types)} "
                                           f"arguments, the function {len(function.args.args)}")
                self.params[name] = types
        self.changed = True
        while self.changed:
            self.changed = False
            for name in functions:
                self._infer(name)

    def callee(self, name: str) -> str | None:
        """The kernel a call of ``name`` runs (through an alias), or None."""
        name = self.aliases.get(name, name)
        return name if name in self.functions else None

    def env(self, name: str) -> dict[str, Scalar | Array]:
        function = self.functions[name]
        env = {arg.arg: t for arg, t in zip(function.args.args, self.params[name], strict=True)
               if t is not None}
        env.update(self.locals[name])
        return env

    def _set_local(self, function: str, name: str, value: Scalar | Array) -> None:
        known = self.locals[function].get(name)
        if known != value and not (isinstance(known, Array) and isinstance(value, Scalar)):
            self.locals[function][name] = value
            self.changed = True

    def _infer(self, name: str) -> None:
        function = self.functions[name]
        for node in ast.walk(function):
            env = self.env(name)
            if isinstance(node, ast.Assign):
                value = self.type_of(node.value, env)
                for target in node.targets:
                    self._bind(name, target, node.value, value, env)
            elif isinstance(node, ast.For) and isinstance(node.target, ast.Name):
                iterated = self.type_of(node.iter, env)
                element = iterated.element() if isinstance(iterated, Array) else NUM
                self._set_local(name, node.target.id, element)
            elif isinstance(node, ast.Return) and node.value is not None:
                if self.type_of(node.value, env) == U64 and self.returns[name] != U64:
                    self.returns[name] = U64
                    self.changed = True
            elif isinstance(node, ast.Call) and isinstance(node.func, ast.Name) \
                    and self.callee(node.func.id) is not None:
                callee = self.callee(node.func.id)
                for k, argument in enumerate(node.args):
                    kind = self.type_of(argument, env)
                    known = self.params[callee][k] if k < len(self.params[callee]) else NUM
                    if kind is not None and known != kind and (
                            known is None or isinstance(kind, Array)):
                        self.params[callee][k] = kind
                        self.changed = True

    def _bind(self, function: str, target: ast.expr, node: ast.expr,
              value: Scalar | Array | None, env: dict) -> None:
        if isinstance(target, ast.Name):
            if value is not None:
                self._set_local(function, target.id, value)
        elif isinstance(target, ast.Tuple) and isinstance(node, ast.Tuple):
            for element, part in zip(target.elts, node.elts, strict=True):
                self._bind(function, element, part, self.type_of(part, env), env)

    def type_of(self, node: ast.expr, env: dict) -> Scalar | Array | None:
        """The type of an expression (None: not known yet)."""
        if isinstance(node, ast.Name):
            if node.id in env:
                return env[node.id]
            return NUM if node.id in self.names else None  # a local not typed yet
        if isinstance(node, ast.Subscript):
            base = self.type_of(node.value, env)
            if not isinstance(base, Array):
                return None if base is None else NUM
            indices = node.slice.elts if isinstance(node.slice, ast.Tuple) else [node.slice]
            dropped = sum(not isinstance(index, ast.Slice) for index in indices)
            remaining = base.ndim - dropped
            return base.element() if remaining <= 0 else Array(remaining, base.dtype)
        if isinstance(node, ast.Call):
            return self._call_type(node, env)
        if isinstance(node, ast.BinOp):
            left, right = self.type_of(node.left, env), self.type_of(node.right, env)
            return U64 if U64 in (left, right) and not isinstance(node.op, ast.Div) else NUM
        if isinstance(node, ast.IfExp):
            return self.type_of(node.body, env)
        if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name):
            return NUM
        return NUM

    def _call_type(self, node: ast.Call, env: dict) -> Scalar | Array | None:
        func = node.func
        if isinstance(func, ast.Name):
            callee = self.callee(func.id)
            return NUM if callee is None else self.returns[callee]
        if isinstance(func, ast.Attribute):
            owner = func.value
            if isinstance(owner, ast.Name) and owner.id == "np":
                if func.attr == "uint64":
                    return U64
                if func.attr in ("empty", "zeros"):
                    shape = node.args[0]
                    return Array(len(shape.elts) if isinstance(shape, ast.Tuple) else 1)
                return NUM
            if func.attr == "copy":
                return self.type_of(owner, env)
            if func.attr == "reshape":
                shape = node.args[0] if len(node.args) == 1 else ast.Tuple(node.args)
                base = self.type_of(owner, env)
                dtype = base.dtype if isinstance(base, Array) else "f64"
                return Array(len(shape.elts) if isinstance(shape, ast.Tuple) else 1, dtype)
        return NUM


class _FunctionWriter:
    """Writes one function's JavaScript, given the inferred types."""

    def __init__(self, inference: _Inference, name: str, constants: frozenset[str]) -> None:
        self.inference = inference
        self.name = name
        self.function = inference.functions[name]
        self.constants = constants
        self.lines: list[str] = []
        self.temporaries = 0

    def fail(self, node: ast.AST, what: str) -> TranslationError:
        return TranslationError(f"{self.name}, line {getattr(node, 'lineno', '?')}: {what} is "
                                "outside the kernels' Python subset (diffdrive_gym.export."
                                "kernel_js)")

    def env(self) -> dict:
        return self.inference.env(self.name)

    def type_of(self, node: ast.expr) -> Scalar | Array | None:
        return self.inference.type_of(node, self.env())

    # Expressions -----------------------------------------------------------------------

    def expr(self, node: ast.expr) -> str:
        method = getattr(self, f"_expr_{type(node).__name__}", None)
        if method is None:
            raise self.fail(node, f"the expression {type(node).__name__}")
        return method(node)

    def _expr_Constant(self, node: ast.Constant) -> str:
        value = node.value
        if isinstance(value, bool):
            return "true" if value else "false"
        if isinstance(value, (int, float)):
            text = repr(value)
            if text in ("inf", "-inf", "nan"):
                return {"inf": "Infinity", "-inf": "-Infinity", "nan": "NaN"}[text]
            return text
        if isinstance(value, str):  # only docstrings reach here (and are dropped earlier)
            raise self.fail(node, "a string constant")
        raise self.fail(node, f"the constant {value!r}")

    def _expr_Name(self, node: ast.Name) -> str:
        return {"True": "true", "False": "false"}.get(node.id, _js_name(node.id))

    def _expr_UnaryOp(self, node: ast.UnaryOp) -> str:
        operand = self.expr(node.operand)
        if isinstance(node.op, ast.USub):
            return f"(-{operand})"
        if isinstance(node.op, ast.UAdd):
            return f"(+{operand})"
        if isinstance(node.op, ast.Not):
            return f"(!{operand})"
        raise self.fail(node, "the unary operator ~")

    def _u64_operand(self, node: ast.expr) -> str:
        if isinstance(node, ast.Constant) and isinstance(node.value, int) \
                and not isinstance(node.value, bool):
            return f"{node.value}n"
        if self.type_of(node) != U64:
            raise self.fail(node, "mixing uint64 with a non-uint64 value")
        return self.expr(node)

    def _expr_BinOp(self, node: ast.BinOp) -> str:
        left_type, right_type = self.type_of(node.left), self.type_of(node.right)
        if U64 in (left_type, right_type) and not isinstance(node.op, ast.Div):
            if isinstance(node.op, ast.Mod):
                text = f"({self._u64_operand(node.left)} % {self._u64_operand(node.right)})"
                return text
            if type(node.op) not in _BINARY or isinstance(node.op, ast.Div):
                raise self.fail(node, f"the uint64 operator {type(node.op).__name__}")
            text = (f"({self._u64_operand(node.left)} {_BINARY[type(node.op)]} "
                    f"{self._u64_operand(node.right)})")
            return f"BigInt.asUintN(64, {text})" if isinstance(node.op, _WRAPPING) else text
        left, right = self.expr(node.left), self.expr(node.right)
        if U64 in (left_type, right_type):  # true division of a uint64: a float
            left = f"Number({left})" if left_type == U64 else left
            right = f"Number({right})" if right_type == U64 else right
        if isinstance(node.op, ast.Mod):
            return f"__mod({left}, {right})"
        if isinstance(node.op, ast.FloorDiv):
            return f"Math.floor({left} / {right})"
        if isinstance(node.op, ast.Pow):
            return f"Math.pow({left}, {right})"
        if type(node.op) not in _BINARY:
            raise self.fail(node, f"the operator {type(node.op).__name__}")
        if isinstance(node.op, (ast.BitXor, ast.BitAnd, ast.BitOr, ast.RShift, ast.LShift)):
            raise self.fail(node, "a bit operation on a non-uint64 value")
        return f"({left} {_BINARY[type(node.op)]} {right})"

    def _expr_BoolOp(self, node: ast.BoolOp) -> str:
        joiner = " && " if isinstance(node.op, ast.And) else " || "
        return "(" + joiner.join(self.expr(value) for value in node.values) + ")"

    def _expr_Compare(self, node: ast.Compare) -> str:
        parts, left = [], node.left
        for op, right in zip(node.ops, node.comparators, strict=True):
            if type(op) not in _COMPARE:
                raise self.fail(node, f"the comparison {type(op).__name__}")
            parts.append(f"({self.expr(left)} {_COMPARE[type(op)]} {self.expr(right)})")
            left = right
        return parts[0] if len(parts) == 1 else "(" + " && ".join(parts) + ")"

    def _expr_IfExp(self, node: ast.IfExp) -> str:
        return f"({self.expr(node.test)} ? {self.expr(node.body)} : {self.expr(node.orelse)})"

    def _expr_Attribute(self, node: ast.Attribute) -> str:
        owner = node.value
        if isinstance(owner, ast.Name) and owner.id in ("math", "np") \
                and node.attr in _MATH_CONSTANTS:
            return _MATH_CONSTANTS[node.attr]
        raise self.fail(node, f"the attribute .{node.attr}")

    def _index(self, node: ast.expr, base: str) -> str:
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub) \
                and isinstance(node.operand, ast.Constant):
            return f"{base}.length - {node.operand.value}"
        return self.expr(node)

    def _expr_Subscript(self, node: ast.Subscript) -> str:
        if isinstance(node.value, ast.Attribute) and node.value.attr == "shape":
            return self._shape(node)
        base_type = self.type_of(node.value)
        base = self.expr(node.value)
        if not isinstance(base_type, Array):
            raise self.fail(node, "indexing a value that is not an array")
        indices = node.slice.elts if isinstance(node.slice, ast.Tuple) else [node.slice]
        if len(indices) > base_type.ndim:
            raise self.fail(node, f"{len(indices)} indices into a {base_type.ndim}-D array")
        text = base
        for position, index in enumerate(indices):
            if isinstance(index, ast.Slice):
                if index.step is not None:
                    raise self.fail(node, "a slice with a step")
                full = index.lower is None and index.upper is None
                if position == len(indices) - 1 and full:
                    break  # a[i, :] is row i; a[:] is a
                if position != 0:
                    raise self.fail(node, "a slice after the first index")
                lower = "0" if index.lower is None else self.expr(index.lower)
                method = "slice" if base_type.ndim == 2 else "subarray"
                bounds = lower if index.upper is None else f"{lower}, {self.expr(index.upper)}"
                text = f"{text}.{method}({bounds})"
                if len(indices) > 1:
                    raise self.fail(node, "a row slice with further indices")
            else:
                text = f"{text}[{self._index(index, text)}]"
        return text

    def _shape(self, node: ast.Subscript) -> str:
        owner = node.value.value
        owner_type = self.type_of(owner)
        axis = node.slice
        if not (isinstance(owner_type, Array) and isinstance(axis, ast.Constant)):
            raise self.fail(node, "a .shape[] that is not of an array with a constant axis")
        base = self.expr(owner)
        if axis.value == 0:
            return f"{base}.length"
        if axis.value == 1 and owner_type.ndim == 2:
            return f"{base}.cols"
        raise self.fail(node, f".shape[{axis.value}] of a {owner_type.ndim}-D array")

    def _expr_Call(self, node: ast.Call) -> str:
        if node.keywords:
            raise self.fail(node, "a call with keyword arguments")
        func = node.func
        shaped = isinstance(func, ast.Attribute) and func.attr in ("empty", "zeros", "reshape")
        args = [] if shaped else [self.expr(argument) for argument in node.args]
        if isinstance(func, ast.Name):
            name = func.id
            if self.inference.callee(name) is not None or name in _MODEL_FUNCTIONS:
                return f"{_js_name(name)}({', '.join(args)})"
            if name == "int":
                return f"Math.trunc({args[0]})"
            if name == "float":
                return f"Number({args[0]})"
            if name == "abs":
                return f"Math.abs({args[0]})"
            if name in ("min", "max") and len(args) >= 2:
                return f"Math.{name}({', '.join(args)})"
            if name == "len":
                return f"{args[0]}.length"
            if name == "bool":
                return f"Boolean({args[0]})"
            raise self.fail(node, f"a call of {name}()")
        if isinstance(func, ast.Attribute):
            owner = func.value
            if isinstance(owner, ast.Name) and owner.id in ("math", "np") \
                    and func.attr in _MATH:
                return f"{_MATH[func.attr]}({', '.join(args)})"
            if isinstance(owner, ast.Name) and owner.id == "np":
                return self._numpy_call(node, func.attr, args)
            if func.attr == "copy" and not args:
                return f"__copy({self.expr(owner)})"
            if func.attr == "reshape":
                shape = node.args[0] if len(node.args) == 1 else ast.Tuple(node.args)
                if not (isinstance(shape, ast.Tuple) and len(shape.elts) == 2):
                    raise self.fail(node, "a reshape to anything but (rows, cols)")
                rows, cols = (self.expr(e) for e in shape.elts)
                return f"__rows({self.expr(owner)}, {rows}, {cols})"
        raise self.fail(node, "this call")

    def _numpy_call(self, node: ast.Call, name: str, args: list[str]) -> str:
        if name == "uint64":
            argument = node.args[0]
            if isinstance(argument, ast.Constant) and isinstance(argument.value, int):
                return f"{argument.value}n"
            return f"BigInt.asUintN(64, BigInt({args[0]}))"
        if name == "float32":
            return f"Math.fround({args[0]})"
        if name == "float64":
            return f"Number({args[0]})"
        if name in ("int64", "intp"):
            return f"Math.trunc({args[0]})"
        if name in ("empty", "zeros"):
            shape = node.args[0]
            if isinstance(shape, ast.Tuple):
                if len(shape.elts) != 2:
                    raise self.fail(node, "an array of more than 2 dimensions")
                rows, cols = (self.expr(e) for e in shape.elts)
                return f"__matrix({rows}, {cols})"
            return f"new Float64Array({self.expr(shape)})"
        raise self.fail(node, f"np.{name}()")

    # Statements ------------------------------------------------------------------------

    def emit(self, depth: int, text: str) -> None:
        self.lines.append("    " * depth + text)

    def block(self, body: list[ast.stmt], depth: int) -> None:
        for statement in body:
            self.statement(statement, depth)

    def statement(self, node: ast.stmt, depth: int) -> None:
        method = getattr(self, f"_stmt_{type(node).__name__}", None)
        if method is None:
            raise self.fail(node, f"the statement {type(node).__name__}")
        method(node, depth)

    def _stmt_Expr(self, node: ast.Expr, depth: int) -> None:
        if isinstance(node.value, ast.Constant) and isinstance(node.value.value, str):
            return  # a docstring
        self.emit(depth, self.expr(node.value) + ";")

    def _stmt_Pass(self, node: ast.Pass, depth: int) -> None:
        pass

    def _stmt_Break(self, node: ast.Break, depth: int) -> None:
        self.emit(depth, "break;")

    def _stmt_Continue(self, node: ast.Continue, depth: int) -> None:
        self.emit(depth, "continue;")

    def _stmt_Return(self, node: ast.Return, depth: int) -> None:
        self.emit(depth, "return;" if node.value is None else f"return {self.expr(node.value)};")

    def _stmt_Raise(self, node: ast.Raise, depth: int) -> None:
        self.emit(depth, f'throw new Error("{self.name}: raised");')

    def _stmt_Assert(self, node: ast.Assert, depth: int) -> None:
        self.emit(depth, f'if (!({self.expr(node.test)})) throw new Error("{self.name}: '
                         'assertion failed");')

    def _assign_one(self, target: ast.expr, value: ast.expr | None, text: str,
                    depth: int) -> None:
        if isinstance(target, ast.Name):
            self.emit(depth, f"{_js_name(target.id)} = {text};")
            return
        if isinstance(target, ast.Subscript):
            target_type = self.type_of(target)
            destination = self.expr(target)
            if isinstance(target_type, Array):
                value_type = None if value is None else self.type_of(value)
                method = "set" if isinstance(value_type, Array) else "fill"
                if target_type.ndim != 1:
                    raise self.fail(target, "assigning to a 2-D block")
                self.emit(depth, f"{destination}.{method}({text});")
            else:
                self.emit(depth, f"{destination} = {text};")
            return
        raise self.fail(target, f"assigning to {type(target).__name__}")

    def _stmt_Assign(self, node: ast.Assign, depth: int) -> None:
        for target in node.targets:
            if isinstance(target, ast.Tuple):
                if not (isinstance(node.value, ast.Tuple)
                        and len(node.value.elts) == len(target.elts)):
                    raise self.fail(node, "unpacking anything but a tuple of the same length")
                names = []
                for part in node.value.elts:  # evaluate every value before assigning any
                    temporary = f"__t{self.temporaries}"
                    self.temporaries += 1
                    self.emit(depth, f"const {temporary} = {self.expr(part)};")
                    names.append(temporary)
                for element, part, temporary in zip(target.elts, node.value.elts, names,
                                                    strict=True):
                    self._assign_one(element, part, temporary, depth)
            else:
                self._assign_one(target, node.value, self.expr(node.value), depth)

    def _stmt_AnnAssign(self, node: ast.AnnAssign, depth: int) -> None:
        if node.value is not None:
            self._assign_one(node.target, node.value, self.expr(node.value), depth)

    def _stmt_AugAssign(self, node: ast.AugAssign, depth: int) -> None:
        combined = ast.BinOp(left=_as_load(node.target), op=node.op, right=node.value)
        ast.copy_location(combined, node)
        text = self._expr_BinOp(combined)
        self._assign_one(node.target, combined, text, depth)

    def _stmt_If(self, node: ast.If, depth: int) -> None:
        self.emit(depth, f"if ({self.expr(node.test)}) {{")
        self.block(node.body, depth + 1)
        orelse = node.orelse
        while len(orelse) == 1 and isinstance(orelse[0], ast.If):
            self.emit(depth, f"}} else if ({self.expr(orelse[0].test)}) {{")
            self.block(orelse[0].body, depth + 1)
            orelse = orelse[0].orelse
        if orelse:
            self.emit(depth, "} else {")
            self.block(orelse, depth + 1)
        self.emit(depth, "}")

    def _stmt_While(self, node: ast.While, depth: int) -> None:
        if node.orelse:
            raise self.fail(node, "while ... else")
        self.emit(depth, f"while ({self.expr(node.test)}) {{")
        self.block(node.body, depth + 1)
        self.emit(depth, "}")

    def _stmt_For(self, node: ast.For, depth: int) -> None:
        if node.orelse:
            raise self.fail(node, "for ... else")
        if not isinstance(node.target, ast.Name):
            raise self.fail(node, "a for loop over anything but one name")
        name = node.target.id
        loop = f"__i{self.temporaries}"
        end = f"__n{self.temporaries}"
        self.temporaries += 1
        iterated = node.iter
        if isinstance(iterated, ast.Call) and isinstance(iterated.func, ast.Name) \
                and iterated.func.id == "range":
            args = [self.expr(a) for a in iterated.args]
            if not 1 <= len(args) <= 3:
                raise self.fail(node, "range() with more than 3 arguments")
            start, stop, step = (["0", *args, "1"] if len(args) == 1 else
                                 [*args, "1"] if len(args) == 2 else args)
            step_node = iterated.args[2] if len(args) == 3 else None
            if step_node is not None and not _constant_int(step_node):
                raise self.fail(node, "range() with a step that is not a constant")
            negative = step_node is not None and _constant_int(step_node) < 0
            test = f"{loop} > {end}" if negative else f"{loop} < {end}"
            self.emit(depth, f"for (let {loop} = {start}, {end} = {stop}; {test}; "
                             f"{loop} += {step}) {{")
        elif isinstance(self.type_of(iterated), Array):
            array = f"__a{self.temporaries}"
            self.emit(depth, f"const {array} = {self.expr(iterated)};")
            self.emit(depth, f"for (let {loop} = 0, {end} = {array}.length; {loop} < {end}; "
                             f"{loop}++) {{")
            loop = f"{array}[{loop}]"
        else:
            raise self.fail(node, "a for loop over anything but range() or an array")
        self.emit(depth + 1, f"{_js_name(name)} = {loop};")
        self.block(node.body, depth + 1)
        self.emit(depth, "}")

    def write(self) -> str:
        function = self.function
        if function.args.vararg or function.args.kwarg or function.args.kwonlyargs \
                or function.args.defaults:
            raise self.fail(function, "a parameter list with defaults, * or **")
        params = [arg.arg for arg in function.args.args]
        self.emit(0, f"function {_js_name(self.name)}({', '.join(map(_js_name, params))}) {{")
        locals_ = [name for name in _assigned_names(function.body)
                   if name not in params and name not in self.constants]
        if locals_:
            self.emit(1, f"let {', '.join(map(_js_name, locals_))};")
        self.block(function.body, 1)
        self.emit(0, "}")
        return "\n".join(self.lines)


def _as_load(node: ast.expr) -> ast.expr:
    copy = ast.parse(ast.unparse(node), mode="eval").body
    return ast.copy_location(copy, node)


def _constant_int(node: ast.expr) -> int | None:
    if isinstance(node, ast.Constant) and isinstance(node.value, int):
        return node.value
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub) \
            and isinstance(node.operand, ast.Constant):
        return -node.operand.value
    return None


def _is_header(node: ast.stmt) -> bool:
    """The generated module's header: imports, the PLAIN switch, ``if not PLAIN:``, the
    entry points' lazy-compiling wrapper (``class Entry``, numba's side of ``kernel``)."""
    if isinstance(node, (ast.Import, ast.ImportFrom)):
        return True
    if isinstance(node, ast.ClassDef) and node.name == "Entry":
        return True
    if isinstance(node, ast.Assign) and any(isinstance(t, ast.Name) and t.id == "PLAIN"
                                            for t in node.targets):
        return True
    if isinstance(node, ast.If) and "PLAIN" in ast.unparse(node.test):
        return True
    return isinstance(node, ast.Expr) and isinstance(node.value, ast.Constant)


@dataclasses.dataclass(frozen=True)
class TranslatedModule:
    """A kernel module in JavaScript.

    Attributes:
        source: ``function (model) { ... }``: called with ``{constants, rhs}`` (the
            model's functions), it returns every kernel and named constant by name.
        functions: the translated kernels' names, in module order.
        constants: the module's named constants and their values.
        entry_points: the kernels with a numba signature (what the module's users call).
    """

    source: str
    functions: tuple[str, ...]
    constants: dict[str, int | float]
    entry_points: tuple[str, ...]


def translate_module(text: str) -> TranslatedModule:
    """The generated kernel module ``text`` (``codegen.module_text``) as JavaScript."""
    tree = ast.parse(text)
    constants: dict[str, int | float] = {}
    aliases: list[tuple[str, str]] = []
    functions: dict[str, ast.FunctionDef] = {}
    for node in tree.body:
        if _is_header(node):
            continue
        if isinstance(node, ast.FunctionDef):
            if node.name not in _SKIPPED_FUNCTIONS:
                functions[node.name] = node
            continue
        if isinstance(node, ast.Assign) and len(node.targets) == 1 \
                and isinstance(node.targets[0], ast.Name):
            name, value = node.targets[0].id, node.value
            if isinstance(value, ast.Name):
                aliases.append((name, value.id))
                continue
            evaluated = ast.literal_eval(value)
            if isinstance(evaluated, (int, float)) and not isinstance(evaluated, bool):
                constants[name] = evaluated
                continue
        raise TranslationError(f"module line {node.lineno}: {ast.unparse(node)[:60]!r} is "
                               "not a constant, an alias or a kernel")
    for alias, target in aliases:  # reference_errors = line_errors: the same function
        if target not in functions:
            raise TranslationError(f"alias {alias} = {target}: no kernel {target}")
    inference = _Inference(functions, dict(aliases), constants)
    names = frozenset(constants)
    lines = ["function (model) {", '"use strict";', JS_RUNTIME.strip()]
    lines += [f"const {_js_name(name)} = {_number(value)};" for name, value in constants.items()]
    lines.append("const constants = model.constants, rhs = model.rhs;")
    translated = []
    for name in functions:
        lines.append(_FunctionWriter(inference, name, names).write())
        translated.append(name)
    lines += [f"const {_js_name(alias)} = {_js_name(target)};" for alias, target in aliases]
    exported = [_js_name(name) for name in
                (*translated, *(alias for alias, _ in aliases), *constants)]
    lines.append("return {" + ", ".join(exported) + ", __rows, __matrix};")
    lines.append("}")
    entry_points = tuple(name for name in translated
                         if _signature_of(functions[name]) is not None)
    return TranslatedModule("\n".join(lines), tuple(translated), constants, entry_points)


_RESERVED = frozenset("""
    arguments await break case catch class const continue debugger default delete do else
    enum eval export extends false finally for function if implements import in instanceof
    interface let new null package private protected public return static super switch this
    throw true try typeof var void while with yield Math Number BigInt Array Infinity NaN
    model constants rhs""".split())
"""Names a kernel may use in Python that JavaScript reserves (or the module uses)."""


def _js_name(name: str) -> str:
    """A Python name as a JavaScript identifier (reserved words get a trailing _)."""
    if name in ("constants", "rhs"):
        return name  # the model's functions, bound from ``model``
    return f"{name}_" if name in _RESERVED else name


def _number(value: int | float) -> str:
    text = repr(value)
    return {"inf": "Infinity", "-inf": "-Infinity", "nan": "NaN"}.get(text, text)
