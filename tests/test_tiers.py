"""The tiers keep themselves right: a test that starts a child process without the
``processes`` mark fails, naming the command, so `ros2_ws/test.sh --quick` never runs one
(tests/conftest.py; the tests it runs are in tests/tiers_probe/probe.py)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.processes

TESTS = Path(__file__).resolve().parent
PROBE = TESTS / "tiers_probe" / "probe.py"


def run_probe(*args: str) -> subprocess.CompletedProcess[str]:
    env = {k: v for k, v in os.environ.items() if k not in ("PYTEST_ADDOPTS", "PYTEST_XDIST_WORKER")}
    return subprocess.run(
        [sys.executable, "-m", "pytest", "-p", "no:cacheprovider", "-rA", str(PROBE), *args],
        cwd=TESTS.parent,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )


def test_an_unmarked_test_that_starts_a_process_fails_naming_it():
    proc = run_probe()
    assert proc.returncode == 1, proc.stdout[-3000:]
    assert "1 failed, 2 passed" in proc.stdout
    assert "FAILED" in proc.stdout and "test_unmarked_starts_a_child" in proc.stdout
    assert "started a child process (true) but is not marked `processes`" in proc.stdout
    assert "PASSED tests/tiers_probe/probe.py::test_marked_starts_a_child" in proc.stdout
    assert "PASSED tests/tiers_probe/probe.py::test_unmarked_asks_platform_for_the_processor" in proc.stdout


def test_the_quick_tier_leaves_the_marked_tests_out():
    proc = run_probe("-m", "not processes")
    assert "1 failed, 1 passed, 1 deselected" in proc.stdout, proc.stdout[-3000:]
    ran = [line for line in proc.stdout.splitlines() if line.startswith(("PASSED", "FAILED"))]
    assert not any("::test_marked_starts_a_child" in line for line in ran)
