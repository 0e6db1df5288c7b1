"""The Monte Carlo study over the ROS system (``uavcoop montecarlo --transport ros``): every
mission a real multi-process ROS mission through run_mission.sh, the rows those of the
in-process study for the same seed."""

from __future__ import annotations

import csv
import json
import os
import subprocess
import sys
from pathlib import Path

import processes
import pytest

from uav_coop.studies import montecarlo as mc

pytestmark = pytest.mark.processes  # every test here starts processes (tests/conftest.py: tiers)

WS = Path(__file__).resolve().parents[2] / "ros2_ws"
STUDY = ["montecarlo", "--configs", "1", "--levels", "1", "--planners", "mppp,horizon", "--seed", "3", "--no-plots"]


def uavcoop(*args: str, env: dict[str, str] | None = None) -> subprocess.CompletedProcess[str]:
    return processes.run([sys.executable, "-m", "uav_coop.cli", *args], timeout=500, env=env)


def rows(folder: Path) -> list[dict[str, str]]:
    with (folder / "runs.csv").open() as fh:
        return [{k: v for k, v in r.items() if k not in mc.TIMING_COLUMNS} for r in csv.DictReader(fh)]


def test_a_study_over_the_ros_system_has_the_in_process_rows(tmp_path):
    env = {**os.environ, "UAV_COOP_WS": str(WS)}
    ros = uavcoop(*STUDY, "--transport", "ros", "--workers", "2", "--out", str(tmp_path / "ros"), env=env)
    assert ros.returncode == 0, ros.stderr[-3000:]
    assert "each mission a multi-process ROS mission" in ros.stderr
    local = uavcoop(*STUDY, "--out", str(tmp_path / "local"))
    assert local.returncode == 0, local.stderr[-3000:]
    got, expected = rows(tmp_path / "ros"), rows(tmp_path / "local")
    assert len(expected) == 1 * 1 * 2 and got == expected  # two missions, flown side by side (--workers 2)
    summary = json.loads((tmp_path / "ros" / "summary.json").read_text())
    assert summary["meta"]["transport"] == "ros"
    local_summary = json.loads((tmp_path / "local" / "summary.json").read_text())
    assert summary["summary"] == local_summary["summary"]  # the statistics follow the rows


def test_the_ros_transport_says_how_to_get_a_workspace(tmp_path):
    env = {k: v for k, v in os.environ.items() if k != "UAV_COOP_WS"}
    proc = uavcoop(*STUDY, "--transport", "ros", "--out", str(tmp_path), env=env)
    assert proc.returncode == 2 and "run it with ros2_ws/uavcoop.sh" in proc.stderr
    proc = uavcoop(*STUDY, "--transport", "ros", "--out", str(tmp_path), env={**env, "UAV_COOP_WS": str(tmp_path)})
    assert proc.returncode == 2 and "holds no run_mission.sh" in proc.stderr
    proc = uavcoop(*STUDY, "--transport", "ros", "--scheduler", "tcp://127.0.0.1:1", "--out", str(tmp_path))
    assert proc.returncode == 2 and "it takes no --scheduler" in proc.stderr
    assert "Traceback" not in proc.stderr
