"""A ROS domain of one's own on this machine: the lock folder that run_mission.sh, the tests
and the benches share (``$TMPDIR/uav_coop_domains``), one ``flock`` per domain 1..101."""

from __future__ import annotations

import fcntl
import os
import random
import tempfile
from pathlib import Path
from typing import IO

LOCK_DIR = Path(os.environ.get("TMPDIR", tempfile.gettempdir())) / "uav_coop_domains"


def claim_domain() -> tuple[int, IO[str]]:
    """A domain no other holder of the lock folder holds, and its lock (held until the file
    is closed or the process ends)."""
    LOCK_DIR.mkdir(parents=True, exist_ok=True)
    for d in random.Random(os.getpid()).sample(range(1, 102), 101):
        fh = (LOCK_DIR / f"{d}.lock").open("w")
        try:
            fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            fh.close()
            continue
        return d, fh
    raise RuntimeError("no free ROS domain in 1..101")
