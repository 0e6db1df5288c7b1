"""Parallel workers keep apart: two pytest-xdist workers, publishing on the topic every
mission uses at the same time, each on the domain its worker claimed, never hear each other,
and write into temporary folders of their own (tests/ros/workers_probe/probe.py)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.processes

PROBE = Path(__file__).resolve().parent / "workers_probe" / "probe.py"
REPO = Path(__file__).resolve().parents[2]


def run_probe(shared: Path, **extra: str) -> subprocess.CompletedProcess[str]:
    shared.mkdir()
    env = {**os.environ, "UAV_COOP_WORKERS_PROBE": str(shared), "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", **extra}
    for name in ("PYTEST_XDIST_WORKER", "PYTEST_ADDOPTS", "UAV_COOP_TEST_TIMINGS"):
        env.pop(name, None)  # the inner run is a pytest run of its own, untimed
    return subprocess.run(
        [sys.executable, "-m", "pytest", "-p", "no:cacheprovider", "-n", "2", "-q", str(PROBE)],
        cwd=REPO,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )


def test_two_workers_have_their_own_domains_and_folders_and_do_not_hear_each_other(tmp_path, domain):
    proc = run_probe(tmp_path / "shared")
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-2000:]
    assert "2 passed" in proc.stdout
    shared = tmp_path / "shared"
    domains = {p.stem: p.read_text() for p in shared.glob("*.domain")}
    folders = {p.stem: p.read_text() for p in shared.glob("*.tmp")}
    assert sorted(domains) == ["gw0", "gw1"]  # one test on each worker
    assert len(set(domains.values())) == 2, domains
    assert len(set(folders.values())) == 2 and all(Path(f).is_dir() for f in folders.values()), folders
    assert {p.stem: p.read_text() for p in shared.glob("*.heard")} == {"gw0": "gw0", "gw1": "gw1"}

    # The control: both workers forced onto one domain hear each other, so the probe can tell.
    control = run_probe(tmp_path / "control", UAV_COOP_WORKERS_PROBE_DOMAIN=str(domain))
    assert control.returncode == 1 and "2 failed" in control.stdout, control.stdout[-3000:]
    assert "worker gw0 heard ['gw1']" in control.stdout and "worker gw1 heard ['gw0']" in control.stdout
