"""Message tags (uav_coop_ros.auth): a signed message verifies after the wire's round trip
(the relay's types over the very bytes sent, the others over their fields), and any changed
field or byte, another link's key, another team's (one key file shared), another type or
another mission's secret fails it; key files are refused unless only their owner can read
them."""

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
from uav_coop_msgs.msg import Command, MissionStatus, RadioDelivery, TeamMessage
from uav_coop_ros.auth import (
    BYTE_SIGNED,
    KeyFileError,
    Keyring,
    canonical,
    new_key_file,
    read_key_file,
    uav_role,
)
from uav_coop_ros.node_tools import sim_time
from world_sim import conversions as world_conv

SECRET = bytes(range(32))


def team_msg(sender: int, step: int):
    sensed = (((sender + 3, 5), None), ((sender + 4, 5), 1))
    report = TeamReport(sender, step, step, (sender + 3, 5), 2, sensed, (9, 9), ((4, 6), (5, 7)))
    return agent_conv.report_to_msg(report, sim_time(step, 1.0))


def samples():
    stamp = sim_time(7, 1.0)
    transit = agent_conv.transit_report_to_msg(
        TransitReport(1, 7, Pose(3.0, 4.0, 0.5), False, Threat((10.0, 10.0), 0.5, 3.0)), stamp
    )
    radios = [team_msg(s, 7) for s in (0, 2, 3)]
    return {
        "Observation": world_conv.observation_to_msg(SearchObservation(1, 7, (4, 5), 3, None), stamp),
        "Command": Command(step=7, uav_id=1, wanted_heading_deg=90),
        "TeamMessage": team_msg(1, 7),
        "TransitReport": transit,
        "RadioDelivery": world_conv.radio_delivery_to_msg(7, 1, radios, stamp),
        "MissionStatus": MissionStatus(step=7, scenario="default", live_uavs=[0, 1, 2, 3]),
        "Heartbeat": world_conv.heartbeat_to_msg(1_700_000_000_000_000_000, 12, stamp),
    }


def sent(keys: Keyring, msg, role: str) -> bytes:
    """What a node publishes: the relay's types sealed over their bytes, the others signed."""
    if isinstance(msg, BYTE_SIGNED):
        return keys.sign_bytes(msg, role)
    return bytes(serialize_message(keys.sign(msg, role)))


def verifies(keys: Keyring, raw: bytes, msg_type, role: str) -> bool:
    """What a node checks: the bytes as they came, or the message rclpy made of them."""
    if msg_type in BYTE_SIGNED:
        return keys.verify_bytes(raw, msg_type, role)
    return keys.verify(deserialize_message(raw, msg_type), role)


@pytest.mark.parametrize("name", list(samples()))
def test_a_signed_message_verifies_after_the_wire_and_only_under_its_own_key(name):
    msg = samples()[name]
    cls, keys = type(msg), Keyring(SECRET)
    raw = sent(keys, msg, uav_role(1))
    back, plain = deserialize_message(raw, cls), copy.deepcopy(msg)
    back.auth_tag = plain.auth_tag = [0] * 16
    assert back == plain  # the message itself, unchanged by its tag
    assert verifies(keys, raw, cls, uav_role(1))
    assert not verifies(keys, raw, cls, uav_role(2))  # another link's key
    assert not verifies(Keyring(bytes(32)), raw, cls, uav_role(1))  # another mission's secret
    assert not verifies(Keyring(SECRET, "/blue"), raw, cls, uav_role(1))  # another team, one key file
    assert sent(Keyring(SECRET, "/blue"), copy.deepcopy(msg), uav_role(1))[-16:] != raw[-16:]
    unsigned = bytes(serialize_message(msg))
    unsigned = unsigned[:-16] + bytes(16)
    assert not verifies(keys, unsigned, cls, uav_role(1))


def test_the_relay_types_are_sealed_over_their_bytes_and_only_those():
    keys = Keyring(SECRET)
    report = team_msg(1, 7)
    raw = keys.sign_bytes(report, uav_role(1))
    assert len(raw) == len(serialize_message(report)) and raw[-16:] != bytes(16)
    assert not keys.verify_bytes(raw, RadioDelivery, uav_role(1))  # one type's tag fits no other
    assert not keys.verify_bytes(raw[:19], TeamMessage, uav_role(1))  # too short to hold a tag
    with pytest.raises(TypeError, match="tagged over its bytes"):
        keys.sign(report, uav_role(1))
    with pytest.raises(TypeError, match="tagged over its bytes"):
        keys.verify(report, uav_role(1))
    with pytest.raises(ValueError, match="auth_tag: not this mission's world"):
        keys.opened(raw, TeamMessage, uav_role(2), "world")
    assert keys.opened(raw, TeamMessage, uav_role(1), "world").sender == 1
    with pytest.raises(ValueError, match="do not deserialize"):
        Keyring(None).opened(raw[:30], TeamMessage, uav_role(1), "world")


def test_without_a_secret_tags_are_zeros_and_everything_passes():
    keys = Keyring(None)
    msg = keys.sign(samples()["MissionStatus"], uav_role(0))
    assert list(msg.auth_tag) == [0] * 16 and keys.verify(msg, uav_role(3))
    raw = keys.sign_bytes(team_msg(1, 7), uav_role(0))
    assert raw[-16:] == bytes(16) and keys.verify_bytes(raw, TeamMessage, uav_role(3))


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data(), name=st.sampled_from([n for n, m in samples().items() if not isinstance(m, BYTE_SIGNED)]))
def test_any_changed_field_fails_the_tag(data, name):
    keys = Keyring(SECRET)
    msg = keys.sign(samples()[name], uav_role(1))
    changed = mutate(copy.deepcopy(msg), data)
    changed.auth_tag = msg.auth_tag  # the forger keeps the honest tag
    if canonical(changed) != canonical(msg):
        assert not keys.verify(changed, uav_role(1))


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data(), name=st.sampled_from([n for n, m in samples().items() if isinstance(m, BYTE_SIGNED)]))
def test_any_changed_byte_of_a_relay_message_fails_its_tag(data, name):
    keys = Keyring(SECRET)
    msg = samples()[name]
    raw = bytearray(keys.sign_bytes(msg, uav_role(1)))
    at = data.draw(st.integers(0, len(raw) - 17), label="at")
    raw[at] ^= data.draw(st.integers(1, 255), label="flip")
    assert not keys.verify_bytes(bytes(raw), type(msg), uav_role(1))
    cut = data.draw(st.integers(0, len(raw) - 1), label="cut")
    assert not keys.verify_bytes(bytes(raw[:cut]), type(msg), uav_role(1))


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
