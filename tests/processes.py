"""How tests run a script or a command: in a session of its own, so that one past its
timeout is stopped whole.

``subprocess.run(..., timeout=...)`` kills only the process it started. Whatever that
process started lives on: a benchmark's echo node, a mission's nodes. Its ROS domain's claim
ends with the killed process, the next mission to claim the domain hears those orphans, and
the test that timed out hands its failure to an unrelated one. :func:`run` sends the whole
session SIGTERM instead (``run_mission.sh`` stops its own nodes on it), then SIGKILL, and
fails the test naming the command and showing what it printed.
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
from collections.abc import Sequence
from typing import Any

import pytest

#: Seconds a stopped session gets to clean up (run_mission.sh takes 5 s at most) before SIGKILL.
GRACE_S = 10.0


def stop_session(proc: subprocess.Popen[Any], grace: float = GRACE_S) -> None:
    """SIGTERM to ``proc``'s session (its process group), then SIGKILL if it has not ended."""
    for sig in (signal.SIGTERM, signal.SIGKILL):
        try:
            os.killpg(proc.pid, sig)
        except ProcessLookupError:
            return
        try:
            proc.wait(timeout=grace)
            return
        except subprocess.TimeoutExpired:
            continue


def stop(proc: subprocess.Popen[Any], grace: float = GRACE_S) -> None:
    """SIGTERM to ``proc`` alone (a script started in the test's own session), then SIGKILL."""
    if proc.poll() is not None:
        return
    proc.terminate()
    try:
        proc.wait(timeout=grace)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()


def run(args: Sequence[str | os.PathLike[str]], *, timeout: float, **kwargs: Any) -> subprocess.CompletedProcess[str]:
    """``subprocess.run(args, capture_output=True, text=True)`` in a session of its own; past
    ``timeout`` seconds the whole session is stopped and the test fails."""
    argv = [os.fspath(a) for a in args]
    proc = subprocess.Popen(
        argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True, **kwargs
    )
    try:
        out, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        stop_session(proc)
        out, err = proc.communicate()
        pytest.fail(
            f"`{' '.join(argv)}` did not end within {timeout:g} s (stopped); it said:\n{(err or '')[-3000:]}",
            pytrace=False,
        )
    return subprocess.CompletedProcess(argv, proc.returncode, out, err)


def free_port() -> int:
    """A TCP port on loopback that nothing listens on now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])
