"""Message tags (uav_coop_ros.auth): a signed message verifies after the wire's round trip,
and any changed field, another link's key, another team's (one key file shared) or another
mission's secret fails it; the
world's once-per-relay encoding of nested reports gives the same tags; key files are
refused unless only their owner can read them."""

from __future__ import annotations

import copy
import os

import pytest
from hostile import mutate
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from rclpy.serialization import deserialize_message, serialize_message

from uav_agent import conversions as agent_conv
from uav_coop.planning.dubins import Pose
from uav_coop.sim.mission import SearchObservation
from uav_coop.sim.radio import TeamReport, Threat, TransitReport
from uav_coop_msgs.msg import Command, MissionStatus
from uav_coop_ros.auth import KeyFileError, Keyring, canonical, new_key_file, read_key_file, uav_role
from uav_coop_ros.node_tools import sim_time
from world_sim import conversions as world_conv

SECRET = bytes(range(32))


def team_msg(sender: int, step: int):
    sensed = (((sender + 3, 5), None), ((sender + 4, 5), 1))
    report = TeamReport(sender, step, step, (sender + 3, 5), 2, sensed, (9, 9), ((4, 6), (5, 7)))
    return agent_conv.report_to_msg(report, sim_time(step, 1.0))


def samples():
    keys = Keyring(SECRET)
    stamp = sim_time(7, 1.0)
    transit = agent_conv.transit_report_to_msg(
        TransitReport(1, 7, Pose(3.0, 4.0, 0.5), False, Threat((10.0, 10.0), 0.5, 3.0)), stamp
    )
    radios = [keys.sign(team_msg(s, 7), uav_role(s)) for s in (0, 2, 3)]
    return {
        "Observation": world_conv.observation_to_msg(SearchObservation(1, 7, (4, 5), 3, None), stamp),
        "Command": Command(step=7, uav_id=1, wanted_heading_deg=90),
        "TeamMessage": team_msg(1, 7),
        "TransitReport": transit,
        "RadioDelivery": world_conv.radio_delivery_to_msg(7, 1, radios, stamp),
        "MissionStatus": MissionStatus(step=7, scenario="default", live_uavs=[0, 1, 2, 3]),
        "Heartbeat": world_conv.heartbeat_to_msg(1_700_000_000_000_000_000, 12, stamp),
    }


@pytest.mark.parametrize("name", list(samples()))
def test_a_signed_message_verifies_after_the_wire_and_only_under_its_own_key(name):
    msg = samples()[name]
    keys = Keyring(SECRET)
    keys.sign(msg, uav_role(1))
    back = deserialize_message(serialize_message(msg), type(msg))
    assert keys.verify(back, uav_role(1))
    assert not keys.verify(back, uav_role(2))  # another link's key
    assert not Keyring(bytes(32)).verify(back, uav_role(1))  # another mission's secret
    assert not Keyring(SECRET, "/blue").verify(back, uav_role(1))  # another team, one key file
    assert list(Keyring(SECRET, "/blue").sign(copy.deepcopy(back), uav_role(1)).auth_tag) != list(back.auth_tag)
    unsigned = copy.deepcopy(back)
    unsigned.auth_tag = [0] * 16
    assert not keys.verify(unsigned, uav_role(1))


def test_without_a_secret_tags_are_zeros_and_everything_passes():
    keys = Keyring(None)
    msg = keys.sign(samples()["Command"], uav_role(0))
    assert list(msg.auth_tag) == [0] * 16 and keys.verify(msg, uav_role(3))


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data(), name=st.sampled_from(list(samples())))
def test_any_changed_field_fails_the_tag(data, name):
    keys = Keyring(SECRET)
    msg = keys.sign(samples()[name], uav_role(1))
    changed = mutate(copy.deepcopy(msg), data)
    changed.auth_tag = msg.auth_tag  # the forger keeps the honest tag
    if canonical(changed) != canonical(msg):
        assert not keys.verify(changed, uav_role(1))


def test_relayed_reports_encoded_once_give_the_same_tags():
    deliveries = [samples()["RadioDelivery"] for _ in range(3)]
    shared = deliveries[0].messages  # the same report objects in every delivery, as the relay has
    for d in deliveries:
        d.messages = shared
    plain, once = Keyring(SECRET), Keyring(SECRET)
    expected = [bytes(plain.sign(copy.deepcopy(d), uav_role(1)).auth_tag) for d in deliveries]
    with once.nested_once():
        got = [bytes(once.sign(d, uav_role(1)).auth_tag) for d in deliveries]
    assert got == expected
    assert once._memo is None  # nothing is kept past the relay


def test_key_files_are_made_owner_only_and_refused_otherwise(tmp_path):
    path = new_key_file(tmp_path / "mission.key")
    assert os.stat(path).st_mode & 0o777 == 0o600
    assert len(read_key_file(path)) == 32
    os.chmod(path, 0o640)
    with pytest.raises(KeyFileError, match="readable by others"):
        read_key_file(path)
    (tmp_path / "short.key").write_text("abcd\n")
    os.chmod(tmp_path / "short.key", 0o600)
    with pytest.raises(KeyFileError, match="a mission key has 32"):
        read_key_file(tmp_path / "short.key")
    (tmp_path / "junk.key").write_text("not hex at all\n")
    os.chmod(tmp_path / "junk.key", 0o600)
    with pytest.raises(KeyFileError, match="not 64 hexadecimal digits"):
        read_key_file(tmp_path / "junk.key")
    with pytest.raises(KeyFileError, match="No such file"):
        read_key_file(tmp_path / "missing.key")
    with pytest.raises(KeyFileError, match="not a regular file"):
        read_key_file(tmp_path)
