"""Ctrl-C, SIGTERM and SIGHUP in a command's work: one way to end it, and no second signal cutting short
what is being written (docs/reliability.md). Used by a run, an executor's shutdown and the commands."""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator


class Terminated(KeyboardInterrupt):
    """SIGTERM or SIGHUP, raised where Ctrl-C would raise KeyboardInterrupt."""

    def __init__(self, signum: int):
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


def signal_number(exc: BaseException) -> int:
    """The signal behind an interrupt: SIGINT for a plain KeyboardInterrupt."""
    return getattr(exc, "signum", signal.SIGINT)


@contextlib.contextmanager
def terminate_like_ctrl_c() -> Iterator[None]:
    """SIGTERM and SIGHUP end what runs inside like Ctrl-C does (as :class:`Terminated`)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum, frame):
        raise Terminated(signum)

    old = {s: signal.signal(s, handler) for s in (signal.SIGTERM, signal.SIGHUP)}
    try:
        yield
    finally:
        for s, h in old.items():
            signal.signal(s, h)


@contextlib.contextmanager
def signals_deferred() -> Iterator[list[int]]:
    """While what was kept is written, a second Ctrl-C (or SIGTERM/SIGHUP) cannot cut
    the writing short: it is only noted (in the list this yields), and the command
    ends as the first signal, or the run's end, decided."""
    caught: list[int] = []
    if threading.current_thread() is not threading.main_thread():
        yield caught
        return
    old = {s: signal.signal(s, lambda signum, frame: caught.append(signum))
           for s in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)}
    try:
        yield caught
    finally:
        for s, h in old.items():
            signal.signal(s, h)


def exit_code_of_signal(exc_or_signum: BaseException | int) -> int:
    """128 + the signal that ended the command: 130 for Ctrl-C, 143 for SIGTERM, 129 for SIGHUP."""
    signum = exc_or_signum if isinstance(exc_or_signum, int) else signal_number(exc_or_signum)
    return 128 + int(signum)
