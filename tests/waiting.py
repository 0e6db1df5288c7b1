"""How every test waits: on a condition, up to a deadline, never on the clock alone.

``wait_for(predicate, timeout, what)`` polls ``predicate`` until it is true and returns its
value; past ``timeout`` seconds it fails the test naming ``what`` it waited for. ``spin_until``
does the same while spinning a ROS executor, so that the callbacks the condition depends on
run. A test that must see that something does *not* happen within a window (a node that
stays up, a mission that does not start) uses ``stays_true``: the window is a property of
the code under test, and the test states where it comes from.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any, TypeVar

import pytest

T = TypeVar("T")

#: How often a condition is polled (seconds): short enough that a test ends soon after its
#: condition holds, long enough not to compete for the CPU with what it waits for.
POLL_S = 0.05


def _until(predicate: Callable[[], T], timeout: float, what: str, pause: Callable[[float], object], step: float) -> T:
    end = time.monotonic() + timeout
    while True:
        value = predicate()
        if value:
            return value
        if time.monotonic() >= end:
            pytest.fail(f"timed out after {timeout:g} s waiting for {what}", pytrace=False)
        pause(min(step, max(0.0, end - time.monotonic())))


def wait_for(predicate: Callable[[], T], timeout: float, what: str, poll: float = POLL_S) -> T:
    """``predicate()``'s first true value, polled every ``poll`` s; fails naming ``what`` after
    ``timeout`` s. The predicate runs once more at the deadline, so a slow poll cannot miss it."""
    return _until(predicate, timeout, what, time.sleep, poll)


def spin_until(executor: Any, predicate: Callable[[], T], timeout: float, what: str, spin: float = POLL_S) -> T:
    """Spin ``executor`` (``spin_once(timeout_sec=spin)``) until ``predicate()`` holds; fails
    naming ``what`` after ``timeout`` s."""
    return _until(predicate, timeout, what, lambda s: executor.spin_once(timeout_sec=s), spin)


def stays_true(predicate: Callable[[], Any], window: float, what: str, poll: float = POLL_S) -> None:
    """Fails as soon as ``predicate()`` is false within ``window`` seconds, naming ``what``
    should have held. For the negative checks (a node stays, nothing starts)."""
    end = time.monotonic() + window
    while True:
        if not predicate():
            pytest.fail(f"{what} stopped holding within {window:g} s", pytrace=False)
        if time.monotonic() >= end:
            return
        time.sleep(min(poll, max(0.0, end - time.monotonic())))
