"""Run only by tests/test_tiers.py (``pytest probe.py``), to show what tests/conftest.py does
with a test that starts a child process: unmarked, it fails naming the command; marked
``processes``, it passes; a library's own ``uname`` is not counted."""

from __future__ import annotations

import platform
import subprocess

import pytest


def test_unmarked_starts_a_child():
    subprocess.run(["true"], check=True)


@pytest.mark.processes
def test_marked_starts_a_child():
    subprocess.run(["true"], check=True)


def test_unmarked_asks_platform_for_the_processor():
    platform.uname().processor  # noqa: B018 (Python runs `uname -p` for it)
