"""Ctrl-C that cannot be lost while the runner drives a car.

Python turns SIGINT into a ``KeyboardInterrupt`` raised wherever the main thread is. Inside
rospy's publish path (bare ``except:`` clauses around the socket writes) that exception can
be swallowed, and the car would drive on. :func:`latched_interrupts` installs, for the
duration of an episode, a handler that both raises as usual (the fast path) and latches an
event that the runner's loop checks after every command it sends, so a swallowed interrupt
still ends the episode within one send.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator
from types import FrameType


@contextlib.contextmanager
def latched_interrupts() -> Iterator[threading.Event]:
    """Yield an event set by SIGINT; the handler also raises ``KeyboardInterrupt``.

    Only in the main thread and only over Python's default SIGINT handler: a program that
    installed its own (or ignores SIGINT) keeps it, and the event then never sets.
    """
    latched = threading.Event()
    main = threading.current_thread() is threading.main_thread()
    if not main or signal.getsignal(signal.SIGINT) is not signal.default_int_handler:
        yield latched
        return

    def handler(signum: int, frame: FrameType | None) -> None:
        latched.set()
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGINT, handler)
    try:
        yield latched
    finally:
        signal.signal(signal.SIGINT, previous)


def check(latched: threading.Event) -> None:
    """Raise ``KeyboardInterrupt`` if SIGINT came (and was swallowed) since the episode began."""
    if latched.is_set():
        raise KeyboardInterrupt
