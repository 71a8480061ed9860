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
    previous = signal.signal(signal.SIGTERM, signal.default_int_handler)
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
