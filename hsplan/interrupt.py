"""Stopping a planner on Ctrl-C (or SIGTERM) at a safe point instead of wherever it is.

A KeyboardInterrupt raised asynchronously can land inside a compiled kernel's call (numba
then reports a ``SystemError``) or inside OMPL's C++ loop. While a planner runs,
:func:`stop_on_signals` replaces that with a flag the planner reads between batches: it ends
with the best path found so far and ``stopped_by = "interrupt"``. The blocks nest: an inner one
(the engine inside a staged planner, inside :func:`hsplan.planning.plan`) shares the outer one's
flag, so one Ctrl-C stops every stage. A second signal while the flag is set raises
KeyboardInterrupt at once, for a planner that does not get back to its check.

SIGTERM counts as an interruption inside :func:`sigterm_interrupts` (``hsplan plan`` and the
other long commands use it); otherwise it keeps its default, ending the process. Outside the
main thread, where Python cannot install signal handlers, the flag is never set and a
KeyboardInterrupt behaves as usual.

Outside a planner, a command's Ctrl-C raises KeyboardInterrupt where the program is, and
CPython drops one raised inside a weakref callback (a module lock's, while a module loads:
"Exception ignored in ... _get_module_lock"), so the command would go on as if nothing
happened. :func:`interrupt_handler` therefore also records the signal
(:func:`interrupt_received`), and :func:`raise_if_interrupted` raises it again where a
command commits its work: before a file is renamed into place and when the command ends.
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager


class StopRequest:
    """Set (``requested``) when a stop signal arrived while it was installed."""

    def __init__(self) -> None:
        self.requested = False

    def __bool__(self) -> bool:
        return self.requested


#: Whether :func:`interrupt_handler` has run since :func:`forget_interrupt`.
_RECEIVED: list[bool] = [False]


def interrupt_handler(signum: int, frame: object) -> None:
    """Python's default SIGINT handler (raise KeyboardInterrupt) that also records it."""
    _RECEIVED[0] = True
    raise KeyboardInterrupt


def interrupt_received() -> bool:
    """Whether a signal reached :func:`interrupt_handler` (see the module docstring)."""
    return _RECEIVED[0]


def raise_if_interrupted() -> None:
    """KeyboardInterrupt if a signal reached :func:`interrupt_handler`, even one whose own
    KeyboardInterrupt was dropped (the module docstring)."""
    if _RECEIVED[0]:
        raise KeyboardInterrupt


def forget_interrupt() -> None:
    """Start afresh: no signal received (a command's start, a test's)."""
    _RECEIVED[0] = False


@contextmanager
def recorded_interrupts() -> Iterator[None]:
    """Within the block SIGINT runs :func:`interrupt_handler`; the previous handler and the
    record as it was come back afterwards (in the main thread; elsewhere nothing changes)."""
    if not _main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, interrupt_handler)
    before = _RECEIVED[0]
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
        _RECEIVED[0] = before


#: The request of the outermost active :func:`stop_on_signals` block, if any.
_ACTIVE: list[StopRequest] = []
#: Whether SIGTERM is an interruption (inside :func:`sigterm_interrupts`).
_SIGTERM: list[bool] = [False]


def _main_thread() -> bool:
    return threading.current_thread() is threading.main_thread()


@contextmanager
def sigterm_interrupts() -> Iterator[None]:
    """Within the block SIGTERM acts like Ctrl-C: KeyboardInterrupt, or the planner's flag
    inside :func:`stop_on_signals`."""
    if not _main_thread():
        yield
        return
    previous = signal.signal(signal.SIGTERM, interrupt_handler)
    before = _SIGTERM[0]
    _SIGTERM[0] = True
    try:
        yield
    finally:
        _SIGTERM[0] = before
        signal.signal(signal.SIGTERM, previous)


@contextmanager
def stop_on_signals() -> Iterator[StopRequest]:
    """Within the block SIGINT (and SIGTERM inside :func:`sigterm_interrupts`) set the
    returned flag instead of raising; a second one raises KeyboardInterrupt. Nested blocks
    share the outermost block's flag. The previous handlers come back afterwards."""
    if _ACTIVE:
        yield _ACTIVE[0]
        return
    request = StopRequest()
    if not _main_thread():
        yield request
        return

    def handler(signum: int, frame: object) -> None:
        if request.requested:
            raise KeyboardInterrupt
        request.requested = True

    signals = [signal.SIGINT, signal.SIGTERM] if _SIGTERM[0] else [signal.SIGINT]
    previous = {sig: signal.signal(sig, handler) for sig in signals}
    _ACTIVE.append(request)
    try:
        yield request
    finally:
        _ACTIVE.clear()
        for sig, old in previous.items():
            signal.signal(sig, old)
