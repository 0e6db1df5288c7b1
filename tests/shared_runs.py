"""Expensive runs made once per test run, whichever pytest worker asks for them first.

A mission flown by ``run_mission.sh`` that several tests assert on is a fixture; with
pytest-xdist each worker has its own fixtures, so the run itself is shared through a folder
that every worker of the run sees: the first worker to ask makes it under a file lock, the
others wait for the lock and read what it left (the recipe of pytest-xdist's documentation,
with ``fcntl.flock``). A run that failed leaves no mark of completion, so the next worker to
ask makes it again and fails the same way, in its own tests.
"""

from __future__ import annotations

import fcntl
import json
import os
import shutil
import subprocess
from collections.abc import Callable
from pathlib import Path

import pytest

DONE = ".complete"


def run_root(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The folder every worker of this test run shares (pytest's base temp, or its parent
    when the base temp is a worker's own ``popen-gwN``)."""
    base = tmp_path_factory.getbasetemp()
    return base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base


def once(tmp_path_factory: pytest.TempPathFactory, key: str, produce: Callable[[Path], None]) -> Path:
    """The folder of run ``key``, made by ``produce(folder)`` unless a worker already made it."""
    shared = run_root(tmp_path_factory) / "shared"
    shared.mkdir(exist_ok=True)
    folder = shared / key
    with open(shared / f"{key}.lock", "a") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)  # released when the file closes, also on an exception
        if (folder / DONE).exists():
            return folder
        shutil.rmtree(folder, ignore_errors=True)  # what a failed attempt left
        folder.mkdir()
        produce(folder)
        (folder / DONE).write_text("")
    return folder


def save_completed(folder: Path, name: str, proc: subprocess.CompletedProcess[str]) -> None:
    """Keep a finished command's exit status and output beside the run's files."""
    doc = {
        "args": [str(a) for a in proc.args],
        "returncode": proc.returncode,
        "stdout": proc.stdout,
        "stderr": proc.stderr,
    }
    (folder / f"{name}.proc.json").write_text(json.dumps(doc))


def load_completed(folder: Path, name: str) -> subprocess.CompletedProcess[str]:
    doc = json.loads((folder / f"{name}.proc.json").read_text())
    return subprocess.CompletedProcess(doc["args"], doc["returncode"], doc["stdout"], doc["stderr"])
