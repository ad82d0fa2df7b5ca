"""SIGINT and SIGTERM as exceptions while the command line writes, so that its clean-up
runs for both (`signals_as_interrupts`; docs/command-line.md, "Interrupts")."""

from __future__ import annotations

import os
import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager

__all__ = ["Terminated", "signals_as_interrupts"]


class Terminated(KeyboardInterrupt):
    """Raised in the main thread when the process receives SIGTERM."""


@contextmanager
def signals_as_interrupts() -> Iterator[None]:
    """Within the block, SIGTERM raises `Terminated` (as SIGINT raises
    KeyboardInterrupt), so that clean-up code runs for both; once one has arrived, further
    SIGINT and SIGTERM are ignored until the block ends, so that a second Ctrl-C cannot cut
    the clean-up short."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    import sys

    raised: dict[str, int] = {}

    def _raise(signum, frame):
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        raised["signum"] = signum
        raise Terminated(signum) if signum == signal.SIGTERM else KeyboardInterrupt

    hook = sys.unraisablehook

    def _unraisable(info):
        # the handler ran inside a callback whose exceptions Python ignores (a gc or weakref
        # callback: seen about once in eight SIGTERMs during a sweep): the run would go on
        # with the signals ignored, so the signal is delivered again, outside it
        if isinstance(info.exc_value, KeyboardInterrupt) and "signum" in raised:
            for s in (signal.SIGINT, signal.SIGTERM):
                signal.signal(s, _raise)
            # from another thread, a moment later: the handler then runs in the main
            # thread's own code, not in this hook (where its exception is ignored too)
            threading.Timer(0.01, os.kill, (os.getpid(), raised.pop("signum"))).start()
            return
        hook(info)

    previous = {s: signal.signal(s, _raise) for s in (signal.SIGINT, signal.SIGTERM)}
    sys.unraisablehook = _unraisable
    try:
        yield
    finally:
        sys.unraisablehook = hook
        for s, handler in previous.items():
            signal.signal(s, handler)
