"""Stopping a planner on Ctrl-C (or SIGTERM) at a safe point instead of wherever it is.

A KeyboardInterrupt raised asynchronously can land inside a compiled kernel's call (numba
then reports a ``SystemError``) or inside OMPL's C++ loop. While a planner runs,
:func:`stop_on_signals` replaces that with a flag the planner reads between batches: it ends
with the best path found so far and ``stopped_by = "interrupt"``. SIGTERM is included when the
caller has made it an interruption (``signal.signal(SIGTERM, signal.default_int_handler)``, as
``hsplan plan`` does). Outside the main thread, where Python cannot install signal handlers,
the flag is never set and a KeyboardInterrupt behaves as usual.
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


@contextmanager
def stop_on_signals() -> Iterator[StopRequest]:
    """Within the block, SIGINT (and SIGTERM where it is an interruption) set the returned
    flag instead of raising; the previous handlers come back afterwards."""
    request = StopRequest()
    if threading.current_thread() is not threading.main_thread():
        yield request
        return

    def handler(signum: int, frame: object) -> None:
        request.requested = True

    signals = [signal.SIGINT]
    if signal.getsignal(signal.SIGTERM) is signal.default_int_handler:
        signals.append(signal.SIGTERM)
    previous = {sig: signal.signal(sig, handler) for sig in signals}
    try:
        yield request
    finally:
        for sig, old in previous.items():
            signal.signal(sig, old)
