"""Sphinx extension: dataclass constructors show real types, not unevaluated strings.

A dataclass's generated ``__init__`` carries its fields' annotations as strings (the
modules use ``from __future__ import annotations``) and evaluates them in the module of
the *subclass*, where the base class's names (``ObservationTerm``, ``Mapping``) are not
imported; autodoc then shows the raw strings and cannot link them. ``typing.
get_type_hints`` on the class resolves each field in the module that declared it; those
hints are given to the ``__init__`` before autodoc reads its signature (docs build only).

Fields with a ``default_factory`` show ``<factory>`` as their default, which is no Python
expression (the signature then cannot be parsed at all); it is replaced by the repr of
what the factory makes.
"""

from __future__ import annotations

import dataclasses
import sys
import typing
from typing import Any


def _dataclass_of(obj: Any) -> Any:
    """The dataclass ``obj`` is, or whose ``__init__`` it is, else None."""
    if isinstance(obj, type):
        return obj if dataclasses.is_dataclass(obj) else None
    if getattr(obj, "__name__", None) != "__init__":
        return None
    owner_name = getattr(obj, "__qualname__", "").rpartition(".")[0]
    module = sys.modules.get(getattr(obj, "__module__", "") or "")
    owner = getattr(module, owner_name, None) if module and owner_name else None
    return owner if owner is not None and dataclasses.is_dataclass(owner) else None


def _resolve(app: Any, obj: Any, bound_method: bool) -> None:
    owner = _dataclass_of(obj)
    if owner is None or isinstance(obj, type):
        return
    try:
        hints = typing.get_type_hints(owner)
    except Exception:  # an unresolvable hint: leave autodoc's own handling
        return
    annotations = dict(getattr(obj, "__annotations__", {}))
    for name in annotations:
        if name in hints:
            annotations[name] = hints[name]
    obj.__annotations__ = annotations


def _factory_defaults(app: Any, what: str, name: str, obj: Any, options: Any,
                      signature: str | None, return_annotation: str | None) -> Any:
    owner = _dataclass_of(obj)
    if not signature or "<factory>" not in signature or owner is None:
        return None
    for field in dataclasses.fields(owner):
        if field.default_factory is not dataclasses.MISSING:
            signature = signature.replace("<factory>", repr(field.default_factory()), 1)
    return signature, return_annotation


def setup(app: Any) -> dict[str, Any]:
    app.connect("autodoc-before-process-signature", _resolve)
    app.connect("autodoc-process-signature", _factory_defaults)
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
