"""run_mission.sh's outputs: two missions cannot share an --out, and a failed rerun leaves
the previous results as they were."""

from __future__ import annotations

import json
import subprocess
import time
from pathlib import Path

import pytest

WS = Path(__file__).resolve().parents[2] / "ros2_ws"


@pytest.mark.slow
def test_a_second_mission_into_the_same_out_is_refused_and_the_first_completes(tmp_path):
    out = tmp_path / "out"
    first = subprocess.Popen(
        [str(WS / "run_mission.sh"), "--scenario", "default", "--out", str(out), "--pace", "0.05"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    end = time.monotonic() + 60
    while time.monotonic() < end and not list(out.glob(".run.*")):
        time.sleep(0.1)
    second = subprocess.run(
        [str(WS / "run_mission.sh"), "--scenario", "lossy", "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert second.returncode == 2
    assert f"another mission is writing into {out}" in second.stderr
    assert first.wait(timeout=300) == 0, first.stderr
    doc = json.loads((out / "results.json").read_text())
    assert doc["scenario"] == "default" and doc["all_found"]
    assert not list(out.glob(".run.*"))  # the run folder was emptied into out


@pytest.mark.slow
def test_a_failed_rerun_leaves_the_previous_results(tmp_path):
    out = tmp_path / "out"
    ok = subprocess.run(
        [str(WS / "run_mission.sh"), "--scenario", "default", "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert ok.returncode == 0, ok.stderr
    before = (out / "results.json").read_text()
    # The world cannot start this one: a deadline too short for any UAV to connect fails the
    # mission after the nodes started (the scripts' own checks run before any node).
    failed = subprocess.run(
        [str(WS / "run_mission.sh"), "--scenario", "default", "--out", str(out), "--timeout", "0.5"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert failed.returncode != 0
    assert "the previous results in" in failed.stderr
    assert (out / "results.json").read_text() == before
