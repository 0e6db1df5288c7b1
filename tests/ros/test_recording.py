"""Recording a mission of the ROS system (run_mission.sh --record): the bag an independent
reader reads, equal message for message to the in-process recording, and its replay."""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

import processes
import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rosbags.highlevel import AnyReader
from shared_runs import once
from waiting import spin_until

from uav_coop.bag.compare import differences
from uav_coop.bag.mission import load_result, same_as_results
from uav_coop.bag.record import record_mission
from uav_coop.bag.rosbag2 import read_info
from uav_coop.scenario import load_scenario
from uav_coop.sim.results import comparable
from uav_coop_msgs.msg import MissionStatus
from uav_coop_ros.node_tools import latched_reader

pytestmark = pytest.mark.processes  # every test here starts processes (tests/conftest.py: tiers)

REPO = Path(__file__).resolve().parents[2]
WS = REPO / "ros2_ws"
#: Each row of docs/ros.md's topic table: name and type.
TOPIC_ROW = "| `/"


def documented_topics() -> dict[str, str]:
    out = {}
    for line in (REPO / "docs" / "ros.md").read_text().splitlines():
        if line.startswith(TOPIC_ROW):
            cells = [c.strip().strip("`") for c in line.strip("|").split("|")]
            out[cells[0]] = cells[1].replace("/", "/msg/", 1)
    return out


def run_mission_sh(*args, timeout=300):
    return processes.run([WS / "run_mission.sh", *args], timeout=timeout)


#: Each recorded mission under its own timing: paced and watched live (Foxglove), under
#: callback chaos, or as fast as it goes. None of it may change the mission or its bag.
TIMINGS = {
    "default": ("--chaos", "15", "--chaos-seed", "7"),
    "ingress": ("--pace", "0.3", "--foxglove", "PORT"),
    "transit": (),
}


# Every test of one recording runs on the worker that flies it (tests/conftest.py).
@pytest.fixture(scope="module", params=list(TIMINGS))
def recorded(request, tmp_path_factory):
    """A mission run as the ROS system with --record (and its TIMINGS), and the same recorded
    in process (once per test run: shared_runs.once)."""

    def fly(tmp: Path) -> None:
        timing = [str(processes.free_port()) if a == "PORT" else a for a in TIMINGS[request.param]]
        out, bag = str(tmp / "out"), str(tmp / "ros")
        proc = run_mission_sh("--scenario", request.param, "--out", out, "--record", bag, *timing, timeout=500)
        assert proc.returncode == 0, proc.stderr[-3000:]
        result = record_mission(load_scenario(request.param), tmp / "inproc")
        result.write(tmp / "inproc.json")

    return request.param, once(tmp_path_factory, f"recorded-{request.param}", fly)


def test_paced_watched_or_chaotic_the_mission_is_the_in_process_one(recorded):
    """--pace, --foxglove and --chaos change when things happen, never what: results.json
    whole (but for the timing keys) equals the in-process mission's."""
    import json

    _, tmp = recorded
    ros = comparable(json.loads((tmp / "out" / "results.json").read_text()))
    assert ros == comparable(json.loads((tmp / "inproc.json").read_text()))


def test_an_independent_reader_reads_every_documented_topic_with_its_type(recorded):
    scenario, tmp = recorded
    n = len(load_scenario(scenario).public.vehicles)
    documented = documented_topics()
    with AnyReader([tmp / "ros"]) as reader:
        types = {c.topic: c.msgtype for c in reader.connections}
        counts = {c.topic: c.msgcount for c in reader.connections}
        decoded = sum(1 for c, _, raw in reader.messages() if reader.deserialize(raw, c.msgtype) is not None)
    assert decoded == sum(counts.values()) == read_info(tmp / "ros").message_count
    expected = set()
    for name, type_name in documented.items():
        names = [name.replace("uavN", f"uav{i}") for i in range(n)] if "uavN" in name else [name]
        for topic in names:
            if topic in types:
                assert types[topic] == type_name, topic
                expected.add(topic)
    assert set(types) == expected, "a recorded topic the table does not document"
    for must in ("/clock", "/mission_status", "/world/markers", "/uav0/observation", "/uav0/command", "/uav0/pose"):
        assert counts[must] > 0
    if scenario == "ingress":
        for must in ("/ground/reference_plan", "/ground/pareto_front", "/uav0/transit_out", "/uav0/reference_curve"):
            assert counts[must] > 0


def test_the_ros_bag_equals_the_in_process_recording_message_for_message(recorded):
    _, tmp = recorded
    assert differences(tmp / "ros", tmp / "inproc", limit=50) == []


def test_the_bag_gives_back_the_missions_results_json(recorded):
    import json

    _, tmp = recorded
    results = json.loads((tmp / "out" / "results.json").read_text())
    assert same_as_results(load_result(tmp / "ros"), results) == []


def test_latched_topics_stay_latched_in_the_bag(recorded):
    _, tmp = recorded
    info = read_info(tmp / "ros")
    assert all(q.transient_local for q in info.topic("/mission_status").qos)
    assert not any(q.transient_local for q in info.topic("/uav0/observation").qos)
    assert not any(q.reliable for q in info.topic("/clock").qos)


@pytest.mark.parametrize("kind", ["file", "folder", "unwritable"])
def test_a_bad_record_target_exits_2_before_any_node_starts(tmp_path, kind):
    target = tmp_path / "bag"
    if kind == "file":
        target.write_text("keep")
    elif kind == "folder":
        target.mkdir()
    else:
        target = Path("/proc/1/bag")
    t0 = time.monotonic()
    proc = run_mission_sh("--record", str(target), "--out", str(tmp_path / "out"), timeout=120)
    assert proc.returncode == 2, proc.stderr
    assert "--record" in proc.stderr and "Traceback" not in proc.stderr
    assert "world +" not in proc.stderr  # no node was started
    assert not list((tmp_path / "out").glob(".run.*")) if (tmp_path / "out").exists() else True
    assert time.monotonic() - t0 < 60
    if kind == "file":
        assert target.read_text() == "keep"


def test_a_full_disk_while_recording_ends_in_a_clear_error_and_no_bag_called_whole(tmp_path):
    """The recorder cannot write its bag (a file size limit stands in for a full disk: the
    same OSError from the same write): it says so in one line, no traceback, and exits 1;
    run_mission.sh says the bag is not whole and exits 1, the mission's results.json kept;
    the bag has no metadata.yaml, so no reader takes it for whole. The limit lies between
    the mission's results.json and its bag, both measured in process first."""
    import json
    import resource

    import yaml

    from uav_coop.bag.rosbag2 import BagError
    from uav_coop.scenario import scenario_to_dict
    from uav_coop.sim.runner import run_mission

    doc = scenario_to_dict(load_scenario("default"))
    doc["k_max"] = 30
    scenario = tmp_path / "short.yaml"
    scenario.write_text(yaml.safe_dump(doc))
    results = len(json.dumps(run_mission(load_scenario(str(scenario))).to_dict(), indent=2))
    record_mission(load_scenario(str(scenario)), tmp_path / "inproc")
    bag_size = sum(f.stat().st_size for f in (tmp_path / "inproc").iterdir())
    limit = 2 * results
    assert limit < bag_size // 2, (results, bag_size)  # the bag cannot fit, the results can

    def limited() -> None:
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))

    bag, out = tmp_path / "bag", tmp_path / "out"
    args = ("--scenario", str(scenario), "--record", str(bag), "--out", str(out))
    proc = processes.run([WS / "run_mission.sh", *args], timeout=300, preexec_fn=limited)
    assert proc.returncode == 1, proc.stderr[-3000:]
    assert f"{bag} is not a whole bag" in proc.stderr and "File too large" in proc.stderr
    log = (out / "logs" / "recorder.log").read_text()
    assert "recording failed:" in log and "Traceback" not in log
    assert json.loads((out / "results.json").read_text())["steps"] > 0  # the mission's results, kept
    assert not (bag / "metadata.yaml").exists() and list(bag.glob("*.mcap"))
    with pytest.raises(BagError, match="never finished"):
        read_info(bag)


def test_replay_publishes_the_recording_in_sim_time_with_latched_status(tmp_path, domain):
    """uavcoop bag replay: the recorded status, latched, reaches a late subscriber, and the
    /clock follows the recording."""
    import os

    bag = tmp_path / "bag"
    record_mission(load_scenario("default"), bag)
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
    proc = subprocess.Popen(
        [sys.executable, "-m", "uav_coop.cli", "bag", "replay", str(bag), "--rate", "50"],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain)
    try:
        node = rclpy.create_node("replay_listener", context=ctx)
        statuses = []
        node.create_subscription(MissionStatus, "/mission_status", statuses.append, latched_reader())
        executor = SingleThreadedExecutor(context=ctx)
        executor.add_node(node)
        spin_until(
            executor,
            lambda: statuses and statuses[-1].state == MissionStatus.STATE_DONE,
            60,
            "the replayed final status (STATE_DONE)",
        )
        steps = [s.step for s in statuses]
        assert steps == sorted(steps)
        assert statuses[-1].header.stamp.sec == statuses[-1].step  # sim time: 1 s a step
        node.destroy_node()
    finally:
        rclpy.try_shutdown(context=ctx)
        _, err = proc.communicate(timeout=60)
    assert proc.returncode == 0, err
