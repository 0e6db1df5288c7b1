"""Nodes started by hand do not outlive their mission: when the world goes, every UAV and the
station leave (exit 0, saying why), and a UAV or station alone waits for its world."""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import time
from pathlib import Path

import pytest
from faults import SHM, clean_and_list_leftovers, domain_ports

pytestmark = pytest.mark.processes  # every test here starts processes (tests/conftest.py: tiers)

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
@pytest.mark.parametrize("stop", [signal.SIGTERM, signal.SIGKILL], ids=["stopped", "killed"])
def test_uavs_and_the_station_leave_when_their_world_goes(tmp_path, domain, stop):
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
        os.killpg(world.pid, stop)
        world.wait(timeout=30)
        # A killed world tells nobody: its status writer's liveliness lease (3 s) runs out,
        # well before DDS's 20 s participant lease would.
        wait_for(lambda: all(p.poll() is not None for p in nodes), 15, "a node outlived its world")
        assert [p.returncode for p in nodes] == [0] * len(nodes)
        for name in [*(f"uav{i}" for i in range(4)), "ground"]:
            assert "the world is gone" in (tmp_path / f"{name}.log").read_text(), name
        # What the killed world held, the clean-ups run_mission.sh runs remove, all of it.
        assert clean_and_list_leftovers(domain) == []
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


@pytest.mark.slow
def test_a_killed_uav_leaves_no_zombie_shared_memory_segments(tmp_path):
    layout = ["--uavs-per-process", "1"]  # UAV 1 in a process of its own: the one killed
    proc = subprocess.Popen(
        [
            str(WS / "run_mission.sh"),
            "--scenario",
            "default",
            "--out",
            str(tmp_path / "out"),
            "--pace",
            "0.05",
            *layout,
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        wait_for(
            lambda: any("starting" in p.read_text() for p in (tmp_path / "out").glob(".run.*/logs/world.log")),
            120,
            "the mission did not start",
        )
        out = subprocess.run(["pgrep", "-f", "agent_node.*__node:=uav1"], capture_output=True, text=True).stdout
        pids = [int(p) for p in out.split()]
        assert pids, "UAV 1's process was not found"
        for pid in pids:
            os.kill(pid, signal.SIGKILL)
        _, stderr = proc.communicate(timeout=300)
        assert proc.returncode == 0, stderr  # the mission goes on without UAV 1, marked lost
    finally:
        if proc.poll() is None:
            proc.kill()
    assert json.loads((tmp_path / "out" / "results.json").read_text())["messages"]["lost_uavs"] == [1]
    # run_mission.sh cleaned what the killed process left: Fast DDS's own tool finds no zombie,
    # and no file of the mission's domain is left.
    clean = subprocess.run(["fastdds", "shm", "clean"], capture_output=True, text=True, timeout=60)
    assert "0 zombie ports cleaned" in clean.stdout and "0 zombie segments cleaned" in clean.stdout
    domain = int(re.search(r"run_mission.sh: domain (\d+)", stderr).group(1))
    ports = domain_ports(domain)
    left = [p.name for p in SHM.glob("*fastrtps_port*") if int(re.search(r"port(\d+)", p.name).group(1)) in ports]
    assert left == []


def test_a_second_node_for_one_uav_id_is_refused_with_a_clear_line(tmp_path, domain):
    env = {**os.environ, "ROS_DOMAIN_ID": str(domain), "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    first = start("start_uav.sh", "1", env=env, log=tmp_path / "first.log")
    try:
        wait_for(lambda: "ready" in (tmp_path / "first.log").read_text(), 60, "the first UAV did not start")
        time.sleep(6.0)  # older than the grace: it is the one that stays
        second = subprocess.run(
            ["bash", str(WS / "start_uav.sh"), "1"], env=env, capture_output=True, text=True, timeout=60
        )
        assert "another node already runs UAV 1 on this domain" in second.stderr
        assert first.poll() is None  # the first one stays
    finally:
        os.killpg(first.pid, signal.SIGTERM)
        first.wait(timeout=30)
