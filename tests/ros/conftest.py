"""ROS test helpers: a ROS domain of this test run's own, and loopback-only discovery."""

from __future__ import annotations

import fcntl
import os
import pathlib
import random
import tempfile

import pytest

LOCK_DIR = pathlib.Path(os.environ.get("TMPDIR", tempfile.gettempdir())) / "uav_coop_domains"


def claim_domain() -> tuple[int, object]:
    """A ROS domain no other user of the lock folder holds (the same locks as run_mission.sh)."""
    LOCK_DIR.mkdir(parents=True, exist_ok=True)
    for d in random.Random(os.getpid()).sample(range(1, 102), 101):
        fh = (LOCK_DIR / f"{d}.lock").open("w")
        try:
            fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            fh.close()
            continue
        return d, fh
    raise RuntimeError("no free ROS domain")


_DOMAIN, _LOCK = claim_domain()
os.environ["ROS_DOMAIN_ID"] = str(_DOMAIN)
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"


@pytest.fixture
def domain():
    """A fresh domain for one test (released afterwards)."""
    d, fh = claim_domain()
    yield d
    fh.close()
