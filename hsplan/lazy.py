"""Imports a dependency makes at its own import time that hsplan never uses, deferred.

TOPP-RA imports ``matplotlib.pyplot`` as it loads (for plotting helpers hsplan does not
call), which costs about 0.4 s of every command that times a path. :func:`deferred` puts
stand-ins for such modules in ``sys.modules`` while the dependency is imported, then takes
them out again: the dependency keeps a stand-in that imports the real module on first use,
and any later ``import`` anywhere gets the real module as usual.
"""

from __future__ import annotations

import importlib
import sys
import types
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any


class _Deferred(types.ModuleType):
    """A module that imports the real one of its name when an attribute is first read."""

    def __getattr__(self, name: str) -> Any:
        if sys.modules.get(self.__name__) is self:
            del sys.modules[self.__name__]
        return getattr(importlib.import_module(self.__name__), name)


@contextmanager
def deferred(*names: str) -> Iterator[None]:
    """Within the block, importing any of ``names`` (not yet imported) gives a stand-in; a
    dotted name's stand-in is also an attribute of its parent's."""
    stubs: dict[str, _Deferred] = {}
    for name in names:
        if name not in sys.modules:
            stubs[name] = _Deferred(name)
            sys.modules[name] = stubs[name]
    for name, stub in stubs.items():
        parent, _, child = name.rpartition(".")
        if parent in stubs:
            setattr(stubs[parent], child, stub)
    try:
        yield
    finally:
        for name, stub in stubs.items():
            if sys.modules.get(name) is stub:
                del sys.modules[name]
