"""Mission recordings without ROS (uav_coop.bag): the rosbag2 writer and reader, the message
definitions, the in-process recording and the bag loaded back into a mission's result."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from rosbags.highlevel import AnyReader

from uav_coop.bag import msgdefs
from uav_coop.bag.compare import differences, topic_messages
from uav_coop.bag.mission import BAG_KEYS, load_result, same_as_results
from uav_coop.bag.record import record_mission, topic_spec
from uav_coop.bag.rosbag2 import BagError, BagWriter, Qos, check_bag_target, read_info, read_messages
from uav_coop.scenario import load_scenario
from uav_coop.sim.runner import run_ingress, run_mission


@pytest.fixture(scope="module")
def default_bag(tmp_path_factory):
    """The default mission recorded in process, with its result."""
    bag = tmp_path_factory.mktemp("bags") / "default"
    result = record_mission(load_scenario("default"), bag)
    return bag, result


@pytest.fixture(scope="module")
def ingress_bag(tmp_path_factory):
    bag = tmp_path_factory.mktemp("bags") / "ingress"
    result = record_mission(load_scenario("ingress"), bag)
    return bag, result


# --- message definitions ---------------------------------------------------------------------
def test_complete_definition_lists_every_dependency_once_in_rosbag2s_format():
    text = msgdefs.complete_definition("uav_coop_msgs/msg/RadioDelivery")
    names = [line.split()[1] for line in text.splitlines() if line.startswith("MSG: ")]
    assert len(names) == len(set(names))
    for needed in ("uav_coop_msgs/msg/TeamMessage", "std_msgs/msg/Header", "builtin_interfaces/msg/Time"):
        assert needed in names
    # every dependency follows a line of exactly 80 '=' (rosbag2's message_definition_encoding)
    lines = text.splitlines()
    for k, line in enumerate(lines):
        if line.startswith("MSG: "):
            assert lines[k - 1] == "=" * 80


def test_constants_are_not_fields_and_stamps_are_found_where_they_are():
    assert msgdefs.field_types("visualization_msgs/msg/Marker")[0] == "std_msgs/msg/Header"
    assert msgdefs.stamp_layout("visualization_msgs/msg/MarkerArray") == "first_element"
    assert msgdefs.stamp_layout("rosgraph_msgs/msg/Clock") == "stamp"
    assert msgdefs.stamp_layout("uav_coop_msgs/msg/Observation") == "stamp"
    assert msgdefs.stamp_layout("geometry_msgs/msg/Point") == ""


@given(st.integers(0, 2**31 - 1), st.integers(0, 999_999_999))
@settings(max_examples=50, deadline=None)
def test_stamp_read_from_cdr_is_the_stamp_written(sec, nanosec):
    body = sec.to_bytes(4, "little") + nanosec.to_bytes(4, "little")
    assert msgdefs.stamp_ns("stamp", b"\x00\x01\x00\x00" + body + b"\x04\x00\x00\x00map\x00") == sec * 10**9 + nanosec
    assert msgdefs.stamp_ns("first_element", b"\x00\x01\x00\x00\x01\x00\x00\x00" + body) == sec * 10**9 + nanosec
    assert msgdefs.stamp_ns("first_element", b"\x00\x01\x00\x00\x00\x00\x00\x00" + body) is None  # empty
    assert msgdefs.stamp_ns("stamp", b"\x00\x00\x00\x00" + body) is None  # big-endian: not read


@pytest.mark.parametrize("name", ["std_msgs", "a/b/c/d", "x/srv/Y", "pkg/msg/Not-a-name"])
def test_malformed_type_names_are_refused(name):
    with pytest.raises(msgdefs.MsgDefError):
        msgdefs.normalize_type(name)


def test_an_unknown_type_names_itself():
    with pytest.raises(msgdefs.MsgDefError, match="no_such_msgs/msg/Thing"):
        msgdefs.complete_definition("no_such_msgs/msg/Thing")


# --- writing and reading ---------------------------------------------------------------------
def test_a_bag_written_here_is_read_whole_by_an_independent_reader(tmp_path):
    bag = tmp_path / "b"
    writer = BagWriter(bag, {"scenario": "x"})
    writer.add_topic("/clock", "rosgraph_msgs/msg/Clock", [Qos(reliable=False, depth=1)])
    writer.add_topic("/status", "uav_coop_msgs/msg/MissionStatus", [Qos(transient_local=True, depth=1)])
    for k in range(7):
        writer.write_dict("/clock", k * 10**8, {"clock": {"sec": 0, "nanosec": k * 10**8}})
        status = {"scenario": "x", "step": k, "live_uavs": [0, 2], "auth_tag": bytes(16)}
        writer.write_dict("/status", k * 10**8, {"header": {"stamp": {"sec": 0, "nanosec": k * 10**8}}, **status})
    writer.close()
    info = read_info(bag)
    assert info.message_count == 14 and info.custom_data == {"scenario": "x"}
    assert info.topic("/status").qos[0].transient_local and not info.topic("/clock").qos[0].reliable
    with AnyReader([bag]) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
        steps = [reader.deserialize(raw, c.msgtype).step for c, _, raw in reader.messages() if c.topic == "/status"]
        durability = {c.topic: c.ext.offered_qos_profiles[0].durability.name for c in reader.connections}
    assert counts == {"/clock": 7, "/status": 7}
    assert steps == list(range(7))
    assert durability == {"/clock": "VOLATILE", "/status": "TRANSIENT_LOCAL"}


@pytest.mark.parametrize("kind", ["file", "folder", "empty folder"])
def test_a_bag_is_never_written_over_anything(tmp_path, kind):
    target = tmp_path / "bag"
    if kind == "file":
        target.write_text("keep me")
    else:
        target.mkdir()
        if kind == "folder":
            (target / "keep").write_text("keep me")
    with pytest.raises(BagError, match="exists"):
        check_bag_target(target)
    assert (target.read_text() if kind == "file" else sorted(p.name for p in target.iterdir())) in (
        "keep me",
        ["keep"],
        [],
    )


def test_an_unwritable_parent_is_refused(tmp_path):
    parent = tmp_path / "ro"
    parent.mkdir()
    parent.chmod(0o500)
    try:
        target = parent / "bag" if os.geteuid() != 0 else Path("/proc/1/bag")  # root writes in any folder
        with pytest.raises(BagError, match="cannot write"):
            check_bag_target(target)
    finally:
        parent.chmod(0o700)


def test_a_parent_that_is_a_file_is_refused(tmp_path):
    (tmp_path / "file").write_text("x")
    with pytest.raises(BagError, match="is not a folder"):
        check_bag_target(tmp_path / "file" / "bag")


@pytest.mark.parametrize(
    ("metadata", "message"),
    [
        (None, "no metadata.yaml"),
        ("[1, 2", "not readable YAML"),
        ("rosbag2_bagfile_information: {storage_identifier: sqlite3}", "only mcap bags"),
        ("rosbag2_bagfile_information: {storage_identifier: mcap}", "malformed"),
        ("just text", "no rosbag2_bagfile_information"),
    ],
)
def test_a_malformed_bag_is_named_not_a_traceback(tmp_path, metadata, message):
    bag = tmp_path / "bag"
    bag.mkdir()
    if metadata is not None:
        (bag / "metadata.yaml").write_text(metadata)
    with pytest.raises(BagError, match=message):
        read_info(bag)


def test_a_truncated_mcap_file_is_named(tmp_path, default_bag):
    bag = tmp_path / "cut"
    shutil.copytree(default_bag[0], bag)
    mcap = bag / read_info(bag).files[0]
    mcap.write_bytes(mcap.read_bytes()[: mcap.stat().st_size // 2])
    with pytest.raises(BagError, match="not a readable MCAP file"):
        list(read_messages(bag))


# --- the in-process recording ---------------------------------------------------------------
def test_recording_changes_nothing_of_the_mission(default_bag, ingress_bag):
    assert default_bag[1].mission_dict() == run_mission(load_scenario("default")).mission_dict()
    assert ingress_bag[1].mission_dict() == run_ingress(load_scenario("ingress")).mission_dict()


def test_the_recording_holds_every_topic_with_a_message_per_step(default_bag):
    bag, result = default_bag
    info = read_info(bag)
    steps = result.steps + 1  # k = 0 .. steps
    n = len(result.trajectories)
    counts = {t.name: t.count for t in info.topics}
    for uav in range(n):
        assert counts[f"/uav{uav}/observation"] == steps  # the farewell included
        assert counts[f"/uav{uav}/pose"] == steps
        assert counts[f"/uav{uav}/radio_out"] == counts[f"/uav{uav}/command"] == counts[f"/uav{uav}/radio_in"]
        assert counts[f"/uav{uav}/command"] == result.steps
        assert counts[f"/uav{uav}/belief"] == len(range(0, result.steps, 10))
    assert counts["/clock"] == counts["/mission_status"] == counts["/world/markers"] == steps
    assert "/world/alive" not in counts and counts["/diagnostics"] == 1  # the heartbeat is no record
    for t in info.topics:
        assert t.type == topic_spec(t.name.lstrip("/"))[0]
    times = [m.log_time_ns for m in read_messages(bag, topics=["/clock"])]
    assert times == [k * 10**9 for k in range(steps)]  # the sim time, 1 s a step


def test_the_bag_gives_back_results_json(default_bag, ingress_bag):
    for bag, result in (default_bag, ingress_bag):
        loaded = load_result(bag)
        assert same_as_results(loaded, result.to_dict()) == []
        assert loaded.trajectories == result.trajectories


def test_a_changed_mission_is_a_difference(tmp_path, default_bag):
    other = tmp_path / "other"
    record_mission(load_scenario("default"), other, planner="ppp")
    assert differences(default_bag[0], default_bag[0]) == []
    found = differences(default_bag[0], other)
    assert found, "a mission of another planner recorded the same messages"
    # and what differs is said
    assert all(":" in line for line in found)


def test_load_result_names_a_recording_that_stopped_before_the_end(tmp_path, default_bag):
    bag = tmp_path / "short"
    writer = BagWriter(bag, {"namespace": "/"})
    writer.add_topic("/clock", "rosgraph_msgs/msg/Clock")
    writer.write_dict("/clock", 0, {"clock": {"sec": 0, "nanosec": 0}})
    writer.close()
    with pytest.raises(BagError, match="no final mission status"):
        load_result(bag)


def test_the_bag_and_results_json_disagree_when_they_should(default_bag):
    doc = default_bag[1].to_dict()
    doc["vehicles"][0]["trajectory"][5] = [1, 1, 0]
    doc["targets"][0]["found_step"] = 1
    assert set(same_as_results(load_result(default_bag[0]), doc)) == {"vehicles", "targets"}
    assert "messages.totals" in BAG_KEYS


def test_topic_messages_keeps_only_the_last_diagnostics(default_bag):
    topics = topic_messages(default_bag[0])
    assert len(topics["diagnostics"]) == 1
    first = topics["uav0/observation"][0][1]
    assert "auth_tag" not in first and first["step"] == 0


# --- the command line -------------------------------------------------------------------------
def run_cli(*args):
    return subprocess.run([sys.executable, "-m", "uav_coop.cli", *args], capture_output=True, text=True, timeout=300)


@pytest.mark.processes
def test_uavcoop_run_record_and_bag_info_report(tmp_path):
    bag = tmp_path / "bag"
    proc = run_cli("run", "default", "--out", str(tmp_path / "out"), "--no-plot", "--record", str(bag))
    assert proc.returncode == 0, proc.stderr
    info = run_cli("bag", "info", str(bag))
    assert info.returncode == 0 and "/uav0/observation" in info.stdout and "Messages:" in info.stdout
    report = run_cli("bag", "report", str(bag))
    results = json.loads((tmp_path / "out" / "results.json").read_text())
    assert report.returncode == 0
    assert f"steps {results['steps']} of k_max {results['k_max']}" in report.stdout


@pytest.mark.processes
def test_a_full_disk_while_recording_is_one_error_and_no_bag_called_whole(tmp_path, default_bag):
    """``uavcoop run --record`` under a file size limit smaller than the bag (the write fails
    as on a full disk): one line naming the bag, exit 2, no traceback, no metadata.yaml."""
    import resource

    limit = sum(f.stat().st_size for f in default_bag[0].iterdir()) // 4

    def limited() -> None:
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))

    bag = tmp_path / "bag"
    argv = [sys.executable, "-m", "uav_coop.cli", "run", "default", "--out", str(tmp_path / "out"), "--no-plot"]
    proc = subprocess.run(
        [*argv, "--record", str(bag)], capture_output=True, text=True, timeout=300, preexec_fn=limited
    )
    assert proc.returncode == 2, proc.stderr
    assert "cannot write the bag" in proc.stderr and "not whole" in proc.stderr and "Traceback" not in proc.stderr
    assert not (bag / "metadata.yaml").exists()
    with pytest.raises(BagError, match="never finished"):
        read_info(bag)


@pytest.mark.processes
@pytest.mark.parametrize("make", ["file", "folder"])
def test_uavcoop_run_refuses_a_bag_target_before_any_work(tmp_path, make):
    target = tmp_path / "bag"
    if make == "file":
        target.write_text("keep")
    else:
        target.mkdir()
    proc = run_cli("run", "default", "--out", str(tmp_path / "out"), "--record", str(target))
    assert proc.returncode == 2
    assert "--record" in proc.stderr and "Traceback" not in proc.stderr
    assert not (tmp_path / "out" / "results.json").exists()


@pytest.mark.processes
@pytest.mark.parametrize("verb", ["info", "report", "replay"])
def test_bag_verbs_name_a_missing_bag(tmp_path, verb):
    proc = run_cli("bag", verb, str(tmp_path / "nothing"))
    assert proc.returncode == 2
    assert "not a bag folder" in proc.stderr and "Traceback" not in proc.stderr


@pytest.mark.processes
def test_replay_refuses_a_rate_that_is_not_positive(default_bag):
    proc = run_cli("bag", "replay", str(default_bag[0]), "--rate", "0")
    assert proc.returncode == 2 and "--rate" in proc.stderr


@pytest.mark.processes
def test_check_target_verb(tmp_path):
    assert run_cli("bag", "check-target", str(tmp_path / "new")).returncode == 0
    assert not (tmp_path / "new").exists()
    assert run_cli("bag", "check-target", str(Path(tmp_path))).returncode == 2
