"""Ctrl-C that cannot get lost.

Python drops an exception raised while a ``__del__`` or weakref callback runs ("Exception ignored
in ..."), so a KeyboardInterrupt can vanish if Ctrl-C lands there. The CLI's handler also records
the request, and long loops call :func:`raise_if_interrupted` at their safe points.
"""
from __future__ import annotations

import signal as _signal
import threading as _threading

INTERRUPTED = _threading.Event()


def _on_sigint(signum, frame):
    INTERRUPTED.set()
    raise KeyboardInterrupt


def install_sigint_handler() -> None:
    """Ctrl-C raises KeyboardInterrupt as usual and is remembered (main thread only)."""
    if _threading.current_thread() is _threading.main_thread() and \
            _signal.getsignal(_signal.SIGINT) is _signal.default_int_handler:
        _signal.signal(_signal.SIGINT, _on_sigint)


def raise_if_interrupted() -> None:
    """Raise KeyboardInterrupt at a safe point if Ctrl-C was pressed, even if its exception was lost."""
    if INTERRUPTED.is_set():
        raise KeyboardInterrupt
