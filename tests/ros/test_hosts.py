"""A team across hosts: the world in one network namespace, the UAVs in another, joined by
a veth pair, as two machines on one subnet would be (docs/ros.md, Nodes on several
machines). Discovery is Fast DDS's multicast over that subnet and every byte goes over UDP
on the veth (no shared memory, no loopback between the two); the mission must equal the
in-process run, whole.

The namespaces, the veth pair and its /24 live inside this machine only and are removed
after the test; nothing is routed beyond them.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from test_multiprocess import WS, assert_same_mission, in_process
from waiting import stays_true, wait_for

from uav_coop_ros.auth import new_key_file

pytestmark = pytest.mark.processes  # every test here starts processes (tests/conftest.py: tiers)


#: Fast DDS's default period between a participant's discovery announcements (its
#: ``leaseDuration_announcementperiod``); the wheels' Fast DDS 2.14 keeps the default.
FASTDDS_ANNOUNCEMENT_PERIOD_S = 3.0


def _ip(*args: str, check: bool = True) -> subprocess.CompletedProcess[str]:
    return subprocess.run(["ip", *args], capture_output=True, text=True, check=check, timeout=30)


def _why_not() -> str | None:
    if sys.platform != "linux" or shutil.which("ip") is None:
        return "needs Linux and iproute2's ip"
    if os.geteuid() != 0:
        return "needs root to make network namespaces"
    return None


class Hosts:
    """Two namespaces ``a`` and ``b`` joined by veth ``veth_a``/``veth_b`` on 10.231.N.0/24."""

    def __init__(self, tag: str, subnet: int) -> None:
        self.a, self.b = f"uvc{tag}a", f"uvc{tag}b"
        self.veth_a, self.veth_b = f"uvc{tag}va", f"uvc{tag}vb"  # at most 15 characters
        self.addr_a, self.addr_b = f"10.231.{subnet}.1", f"10.231.{subnet}.2"

    def make(self) -> None:
        _ip("netns", "add", self.a)
        _ip("netns", "add", self.b)
        _ip("link", "add", self.veth_a, "type", "veth", "peer", "name", self.veth_b)
        for ns, veth, addr in ((self.a, self.veth_a, self.addr_a), (self.b, self.veth_b, self.addr_b)):
            _ip("link", "set", veth, "netns", ns)
            _ip("-n", ns, "addr", "add", f"{addr}/24", "dev", veth)
            _ip("-n", ns, "link", "set", veth, "up")
            _ip("-n", ns, "link", "set", "lo", "up")  # nodes within one host still talk over lo
            # DDS discovery is multicast (239.255.0.1): without a route for it there is none.
            _ip("-n", ns, "route", "add", "224.0.0.0/4", "dev", veth)

    def remove(self) -> None:
        for ns in (self.a, self.b):
            pids = _ip("netns", "pids", ns, check=False).stdout.split()
            for pid in pids:
                with contextlib.suppress(ProcessLookupError, ValueError):
                    os.kill(int(pid), 9)
            _ip("netns", "del", ns, check=False)  # takes its end of the veth pair with it

    def bytes_received(self, ns: str, veth: str) -> int:
        out = _ip("-n", ns, "-j", "-s", "link", "show", veth).stdout
        return int(json.loads(out)[0]["stats64"]["rx"]["bytes"])


def on_host(ns: str, script: str, args: list[str], domain: int, log: Path | None) -> subprocess.Popen[bytes]:
    """``ros2_ws/<script> args`` on host (namespace) ``ns``, as a node on another machine runs."""
    env = {
        **os.environ,
        "ROS_DOMAIN_ID": str(domain),
        "ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET",  # find peers beyond this host
        "FASTDDS_BUILTIN_TRANSPORTS": "UDPv4",  # as between machines: no shared memory
    }
    sink = log.open("w") if log is not None else subprocess.DEVNULL
    return subprocess.Popen(
        ["ip", "netns", "exec", ns, str(WS / script), *args], env=env, stdout=sink, stderr=subprocess.STDOUT
    )


@pytest.fixture
def hosts(domain):
    reason = _why_not()
    if reason:
        pytest.skip(reason)
    made = Hosts(f"{os.getpid() % 10000}{domain}"[-6:], domain)
    try:
        made.make()
    except subprocess.CalledProcessError as exc:
        made.remove()
        pytest.skip(f"cannot make network namespaces here: {exc.stderr.strip()}")
    yield made
    made.remove()


def test_world_and_uavs_on_two_hosts_fly_the_in_process_mission(tmp_path, domain, hosts):
    key = tmp_path / "mission.key"
    new_key_file(key)  # the one secret both hosts share (copied to each machine in real use)
    out = tmp_path / "ros"
    world = on_host(
        hosts.a,
        "start_world.sh",
        ["--scenario", "lossy", "--out", str(out), "--key-file", str(key)],
        domain,
        tmp_path / "world.log",
    )
    uavs = on_host(
        hosts.b, "start_uavs.sh", ["0-3", "--scenario", "lossy", "--key-file", str(key)], domain, tmp_path / "uavs.log"
    )
    try:
        world.wait(timeout=300)
        uavs.wait(timeout=60)
    finally:
        for proc in (world, uavs):
            if proc.poll() is None:
                proc.kill()
    logs = "\n".join((tmp_path / f"{n}.log").read_text()[-2000:] for n in ("world", "uavs"))
    assert world.returncode == 0 and uavs.returncode == 0, logs
    assert "4 of 4 UAVs connected" in (tmp_path / "world.log").read_text()
    doc = json.loads((out / "results.json").read_text())
    assert_same_mission(doc, in_process(tmp_path, "lossy"))
    # Every radio message and command crossed the veth, both ways (hundreds of kB for a mission).
    assert hosts.bytes_received(hosts.a, hosts.veth_a) > 50_000
    assert hosts.bytes_received(hosts.b, hosts.veth_b) > 50_000


def test_without_a_route_between_the_hosts_the_world_waits_for_its_uavs(tmp_path, domain, hosts):
    """The control: the same two hosts with the veth down find no UAV, so the test above
    can only pass over that link."""
    _ip("-n", hosts.a, "link", "set", hosts.veth_a, "down")
    key = tmp_path / "mission.key"
    new_key_file(key)
    log = tmp_path / "world.log"
    out = str(tmp_path / "ros")
    world = on_host(
        hosts.a, "start_world.sh", ["--scenario", "default", "--out", out, "--key-file", str(key)], domain, log
    )
    uavs = on_host(hosts.b, "start_uavs.sh", ["0-3", "--scenario", "default", "--key-file", str(key)], domain, None)
    try:
        wait_for(lambda: "waiting for them" in log.read_text(), 60, "the world to wait for its UAVs")
        # A connected team starts within about 3 s (the test above); the window is three of
        # Fast DDS's participant announcement periods, each a chance for the hosts to meet.
        stays_true(
            lambda: world.poll() is None and "UAVs connected" not in log.read_text(),
            3 * FASTDDS_ANNOUNCEMENT_PERIOD_S,
            "the world waiting, with no UAV",
        )
        assert not Path(tmp_path / "ros" / "results.json").exists()
    finally:
        for proc in (world, uavs):
            proc.kill()
            proc.wait(timeout=30)
