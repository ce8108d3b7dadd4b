"""A SIGINT during an episode is latched, so a swallowed KeyboardInterrupt still stops the car."""

from __future__ import annotations

import os
import signal

import pytest

from agents.car.interrupts import check, latched_interrupts


def test_sigint_raises_and_latches_and_the_handler_is_restored() -> None:
    # Python's own handler, as in a program run from a terminal (another test in this
    # worker may have left a different one)
    outer = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        _raise_latch_restore()
    finally:
        signal.signal(signal.SIGINT, outer)


def _raise_latch_restore() -> None:
    before = signal.getsignal(signal.SIGINT)
    with latched_interrupts() as latched:
        try:  # a bare except in a library swallows the interrupt ...
            os.kill(os.getpid(), signal.SIGINT)
            signal.pthread_sigmask(signal.SIG_BLOCK, [])  # let the handler run
        except KeyboardInterrupt:
            pass
        assert latched.is_set()
        with pytest.raises(KeyboardInterrupt):  # ... and the runner's next check raises
            check(latched)
    assert signal.getsignal(signal.SIGINT) is before


def test_a_custom_handler_is_left_alone() -> None:
    def mine(signum: int, frame: object) -> None:
        del signum, frame

    previous = signal.signal(signal.SIGINT, mine)
    try:
        with latched_interrupts() as latched:
            assert signal.getsignal(signal.SIGINT) is mine
        check(latched)  # never set: nothing raises
    finally:
        signal.signal(signal.SIGINT, previous)
