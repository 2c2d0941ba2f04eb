"""Ctrl-C (and SIGTERM) that cannot get lost.

Python drops an exception raised while a ``__del__`` or weakref callback runs ("Exception ignored
in ..."), so a KeyboardInterrupt can vanish if Ctrl-C lands there. The CLI's handler also records
the request, and long loops call :func:`raise_if_interrupted` at their safe points. SIGTERM (``kill``,
a job scheduler's stop, ``docker stop``) is the same request: by default it ends the process at
once, and the candidate or rank processes it started would train on, orphaned, into its run folder.
"""
from __future__ import annotations

import signal as _signal
import threading as _threading

INTERRUPTED = _threading.Event()


def _on_sigint(signum, frame):
    INTERRUPTED.set()
    raise KeyboardInterrupt


def install_interrupt_handler() -> None:
    """Ctrl-C raises KeyboardInterrupt as usual and is remembered, and so does SIGTERM (main thread
    only; a signal the caller set to be ignored or handled otherwise is left alone)."""
    if _threading.current_thread() is not _threading.main_thread():
        return
    if _signal.getsignal(_signal.SIGINT) is _signal.default_int_handler:
        _signal.signal(_signal.SIGINT, _on_sigint)
    if _signal.getsignal(_signal.SIGTERM) is _signal.SIG_DFL:
        _signal.signal(_signal.SIGTERM, _on_sigint)


def raise_if_interrupted() -> None:
    """Raise KeyboardInterrupt at a safe point if Ctrl-C was pressed, even if its exception was lost."""
    if INTERRUPTED.is_set():
        raise KeyboardInterrupt
