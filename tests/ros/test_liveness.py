"""Nodes started by hand do not outlive their mission: when the world goes, every UAV and the
station leave (exit 0, saying why), and a UAV or station alone waits for its world."""

from __future__ import annotations

import contextlib
import json
import os
import re
import signal
import subprocess
from pathlib import Path

import processes
import pytest
import yaml
from faults import clean_and_list_leftovers, domain_port_files
from status_watch import StatusWatch
from waiting import stays_true, wait_for

from uav_coop import protocol
from uav_coop.scenario import load_scenario, scenario_to_dict
from uav_coop_msgs.msg import MissionStatus
from uav_coop_ros.node_tools import PeerWatch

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


def uav_log_ready(log: Path) -> bool:
    return log.exists() and "ready" in log.read_text()


@pytest.mark.slow
@pytest.mark.parametrize("stop", [signal.SIGTERM, signal.SIGKILL], ids=["stopped", "killed"])
def test_uavs_and_the_station_leave_when_their_world_goes(tmp_path, domain, stop):
    env = {**os.environ, "ROS_DOMAIN_ID": str(domain), "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    # A long, paced mission: it is still running when the world is stopped.
    world = start("start_world.sh", "--scenario", "relay", "--pace", "0.2", env=env, log=tmp_path / "world.log")
    uavs = [
        start("start_uav.sh", str(i), "--scenario", "relay", env=env, log=tmp_path / f"uav{i}.log") for i in range(4)
    ]
    ground = start("start_ground.sh", "--scenario", "relay", env=env, log=tmp_path / "ground.log")
    nodes = [*uavs, ground]
    watch = StatusWatch(domain)
    try:
        watch.wait_for_step(3, 120)  # the team flies: every node has answered three steps
        assert all(p.poll() is None for p in nodes), "a node left while its world ran"
        assert watch.last.state == MissionStatus.STATE_RUNNING, "the mission ended before the world was stopped"
        os.killpg(world.pid, stop)
        world.wait(timeout=30)
        # A killed world tells nobody: its heartbeats stop, and each node leaves once they
        # have been overdue for its grace (well before DDS's 20 s participant lease).
        silence = protocol.HEARTBEAT_OVERDUE_S + PeerWatch.GRACE_S + 2 * PeerWatch.CHECK_PERIOD_S
        wait_for(lambda: all(p.poll() is not None for p in nodes), 3 * silence, "every node to leave after its world")
        assert [p.returncode for p in nodes] == [0] * len(nodes)
        for name in [*(f"uav{i}" for i in range(4)), "ground"]:
            assert "the world is gone" in (tmp_path / f"{name}.log").read_text(), name
        # What the killed world held, the clean-ups run_mission.sh runs remove, all of it
        # (once this test's own reader has left the domain too).
        watch.close()
        assert clean_and_list_leftovers(domain) == []
    finally:
        watch.close()
        for p in [world, *nodes]:
            if p.poll() is None:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait()


def test_a_uav_alone_waits_for_its_world(tmp_path, domain):
    """A UAV that never saw a world waits for one, however long: with a short world grace
    (the parameter a user sets), it is still up after the grace and two looks at the graph."""
    env = {**os.environ, "ROS_DOMAIN_ID": str(domain), "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    grace = 0.2
    uav = start("start_uav.sh", "0", "--", "-p", f"world_grace_s:={grace}", env=env, log=tmp_path / "uav0.log")
    try:
        wait_for(lambda: uav_log_ready(tmp_path / "uav0.log") or uav.poll() is not None, 60, "UAV 0 to start")
        stays_true(lambda: uav.poll() is None, grace + 2 * PeerWatch.CHECK_PERIOD_S, "the UAV waiting for its world")
    finally:
        os.killpg(uav.pid, signal.SIGTERM)
        uav.wait(timeout=30)


def processes_of(marker: str, *words: str) -> list[int]:
    """This machine's processes whose command line holds ``marker`` and every word: other
    tests run nodes of the same names side by side (a scenario path only one test names
    tells them apart)."""
    out = subprocess.run(["pgrep", "-f", marker], capture_output=True, text=True).stdout
    pids = []
    for pid in (int(p) for p in out.split() if int(p) != os.getpid()):
        try:
            cmdline = Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode()
        except OSError:
            continue  # gone meanwhile
        if all(word in cmdline for word in words):
            pids.append(pid)
    return pids


@pytest.mark.slow
def test_a_killed_uav_leaves_no_zombie_shared_memory_segments(tmp_path):
    layout = ["--uavs-per-process", "1"]  # UAV 1 in a process of its own: the one killed
    scenario = tmp_path / "killed_uav.yaml"  # a path only this mission's nodes name
    scenario.write_text(yaml.safe_dump(scenario_to_dict(load_scenario("default"))))
    # Paced, so that the kill lands mid-mission; a short deadline, so that the killed UAV is
    # marked lost after a few missed steps rather than after the production deadlines.
    proc = subprocess.Popen(
        [
            str(WS / "run_mission.sh"),
            "--scenario",
            str(scenario),
            "--out",
            str(tmp_path / "out"),
            "--pace",
            "0.05",
            "--deadline",
            "0.3",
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
            "the mission to start",
        )
        pids = processes_of("agent_node", "__node:=uav1 ", f"scenario:={scenario}")
        assert pids, "UAV 1's process was not found"
        for pid in pids:
            os.kill(pid, signal.SIGKILL)
        _, stderr = proc.communicate(timeout=300)
        assert proc.returncode == 0, stderr  # the mission goes on without UAV 1, marked lost
    finally:
        processes.stop(proc)  # a script stopped by SIGTERM stops its nodes
    assert json.loads((tmp_path / "out" / "results.json").read_text())["messages"]["lost_uavs"] == [1]
    # run_mission.sh cleaned what the killed process left: no file of the mission's domain is
    # left (its own clean-up ran `fastdds shm clean` and uav_coop_ros.shm).
    domain = int(re.search(r"run_mission.sh: domain (\d+)", stderr).group(1))
    assert domain_port_files(domain) == []


def test_a_killed_script_keeps_its_domain_claimed_while_its_nodes_fly_and_leaves_no_key(tmp_path):
    """``kill -9`` of run_mission.sh: its nodes fly on, and the domain stays claimed (they
    hold the claim's socket) until the last of them ends; the mission key was never left
    on disk (the nodes read it through a descriptor they inherited)."""
    from uav_coop_ros.domains import domain_is_claimed

    scenario = tmp_path / "orphaned.yaml"  # a path only this mission's nodes name
    scenario.write_text(yaml.safe_dump(scenario_to_dict(load_scenario("default"))))
    out = tmp_path / "out"
    proc = subprocess.Popen(
        [str(WS / "run_mission.sh"), "--scenario", str(scenario), "--out", str(out), "--pace", "0.5"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    nodes: list[int] = []
    try:
        line = wait_for(lambda: proc.stderr.readline(), 120, "run_mission.sh to say its domain")
        domain = int(re.search(r"run_mission.sh: domain (\d+)", line).group(1))
        wait_for(lambda: any("starting" in p.read_text() for p in out.glob(".run.*/logs/world.log")), 120, "the start")
        os.kill(proc.pid, signal.SIGKILL)  # the script alone: its nodes run in sessions of their own
        proc.wait(timeout=30)
        nodes = processes_of(str(scenario))
        assert nodes, "the mission's nodes were not found"
        assert domain_is_claimed(domain), "the domain was freed while the mission's nodes still fly"
        world = next(pid for pid in nodes if "world_node" in Path(f"/proc/{pid}/cmdline").read_text())
        key = next(arg for arg in Path(f"/proc/{world}/cmdline").read_text().split("\0") if "key_file:=" in arg)
        fd = key.split("key_file:=/dev/fd/")[1]
        assert os.readlink(f"/proc/{world}/fd/{fd}").endswith("(deleted)")  # no key file on disk
    finally:
        for pid in nodes:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(pid, signal.SIGKILL)
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    wait_for(lambda: not processes_of(str(scenario)), 60, "the mission's nodes to end")
    wait_for(lambda: not domain_is_claimed(domain), 30, "the domain to be free once the last node ended")
