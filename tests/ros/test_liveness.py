"""Nodes started by hand do not outlive their mission: when the world goes, every UAV and the
station leave (exit 0, saying why), and a UAV or station alone waits for its world."""

from __future__ import annotations

import os
import signal
import subprocess
import time
from pathlib import Path

import pytest

WS = Path(__file__).resolve().parents[2] / "ros2_ws"


def start(script: str, *args: str, env: dict[str, str], log: Path) -> subprocess.Popen[bytes]:
    return subprocess.Popen(
        ["bash", str(WS / script), *args],
        env=env,
        stdout=log.open("wb"),
        stderr=subprocess.STDOUT,
        start_new_session=True,
    )


def wait_for(condition, timeout_s: float, what: str) -> None:
    end = time.monotonic() + timeout_s
    while not condition():
        assert time.monotonic() < end, what
        time.sleep(0.2)


@pytest.mark.slow
def test_uavs_and_the_station_leave_when_their_world_is_stopped(tmp_path, domain):
    env = {**os.environ, "ROS_DOMAIN_ID": str(domain), "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    # A long, paced mission: it is still running when the world is stopped.
    world = start("start_world.sh", "--scenario", "relay", "--pace", "1", env=env, log=tmp_path / "world.log")
    uavs = [
        start("start_uav.sh", str(i), "--scenario", "relay", env=env, log=tmp_path / f"uav{i}.log") for i in range(4)
    ]
    ground = start("start_ground.sh", "--scenario", "relay", env=env, log=tmp_path / "ground.log")
    nodes = [*uavs, ground]
    try:
        wait_for(lambda: "starting" in (tmp_path / "world.log").read_text(), 120, "the mission did not start")
        time.sleep(2.0)
        assert all(p.poll() is None for p in nodes), "a node left while its world ran"
        os.killpg(world.pid, signal.SIGTERM)
        world.wait(timeout=30)
        wait_for(lambda: all(p.poll() is not None for p in nodes), 60, "a node outlived its world")
        assert [p.returncode for p in nodes] == [0] * len(nodes)
        for name in [*(f"uav{i}" for i in range(4)), "ground"]:
            assert "the world is gone" in (tmp_path / f"{name}.log").read_text(), name
    finally:
        for p in [world, *nodes]:
            if p.poll() is None:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait()


def test_a_uav_alone_waits_for_its_world(tmp_path, domain):
    env = {**os.environ, "ROS_DOMAIN_ID": str(domain), "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    uav = start("start_uav.sh", "0", env=env, log=tmp_path / "uav0.log")
    try:
        wait_for(lambda: "ready" in (tmp_path / "uav0.log").read_text(), 60, "the UAV did not start")
        time.sleep(4.0)  # longer than the grace the watch gives a vanished world
        assert uav.poll() is None
    finally:
        os.killpg(uav.pid, signal.SIGTERM)
        uav.wait(timeout=30)
