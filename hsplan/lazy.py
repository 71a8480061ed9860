"""Imports a dependency makes at its own import time that hsplan never uses, deferred.

TOPP-RA imports ``matplotlib.pyplot`` as it loads (for plotting helpers hsplan does not
call), which costs about 0.4 s of every command that times a path. :func:`deferred` puts
stand-ins for such modules in ``sys.modules`` while the dependency is imported, then takes
them out again: the dependency keeps a stand-in that imports the real module on first use,
and any later ``import`` anywhere gets the real module as usual.

TOPP-RA also imports four names of ``scipy.interpolate`` (another 0.4 s) for interpolators
hsplan does not use (hsplan times its own geometric path, :mod:`hsplan.trajectory.blend`):
with ``lend_names=True``, ``from module import name`` in the block gives a stand-in for the
name that imports the real module when it is first called or an attribute of it is read.
"""

from __future__ import annotations

import importlib
import sys
import types
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any


class _Deferred(types.ModuleType):
    """A module that imports the real one of its name when an attribute is first read (or,
    while it lends names, when a name it lent is first used)."""

    _lending = False

    def __getattr__(self, name: str) -> Any:
        if self._lending:
            if name.startswith("__"):  # the import system asking (``__path__``, ``__spec__``)
                raise AttributeError(name)
            return _DeferredName(self.__name__, name)
        if sys.modules.get(self.__name__) is self:
            del sys.modules[self.__name__]
        return getattr(importlib.import_module(self.__name__), name)


class _DeferredName:
    """A name of a module not yet imported: importing it when called or looked into."""

    def __init__(self, module: str, name: str) -> None:
        self._where = (module, name)

    def _resolve(self) -> Any:
        module, name = self._where
        return getattr(importlib.import_module(module), name)

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        return self._resolve()(*args, **kwargs)

    def __getattr__(self, attribute: str) -> Any:
        if attribute == "_where":  # not set yet (copy, pickle)
            raise AttributeError(attribute)
        return getattr(self._resolve(), attribute)

    def __repr__(self) -> str:
        return f"<deferred {'.'.join(self._where)}>"


@contextmanager
def deferred(*names: str, lend_names: bool = False) -> Iterator[None]:
    """Within the block, importing any of ``names`` (not yet imported) gives a stand-in; a
    dotted name's stand-in is also an attribute of its parent's. With ``lend_names``, names
    imported from a stand-in in the block are stand-ins too (module docstring)."""
    stubs: dict[str, _Deferred] = {}
    for name in names:
        if name not in sys.modules:
            stubs[name] = _Deferred(name)
            stubs[name]._lending = lend_names
            sys.modules[name] = stubs[name]
    for name, stub in stubs.items():
        parent, _, child = name.rpartition(".")
        if parent in stubs:
            setattr(stubs[parent], child, stub)
    try:
        yield
    finally:
        for name, stub in stubs.items():
            stub._lending = False
            if sys.modules.get(name) is stub:
                del sys.modules[name]


@contextmanager
def toppra_imports() -> Iterator[None]:
    """The block that imports TOPP-RA: its plotting (``matplotlib.pyplot``) and its
    interpolators' ``scipy.interpolate`` are loaded only if ever used (module docstring)."""
    with (
        deferred("matplotlib", "matplotlib.pyplot"),
        deferred("scipy.interpolate", lend_names=True),
    ):
        yield
