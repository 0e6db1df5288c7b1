"""The world's raw relay: TeamMessages spliced into a RadioDelivery as bytes decode to the
delivery rclpy would build, at exactly its size, whatever follows them."""

import struct

import pytest
from hostile import damage
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from rclpy.serialization import deserialize_message, serialize_message

from uav_coop import protocol
from uav_coop_msgs.msg import GroundReport, PlanPacket, RadioDelivery, TeamMessage, Threat, TransitReport
from uav_coop_ros import raw_delivery, splice
from uav_coop_ros.auth import Keyring, uav_role
from uav_coop_ros.node_tools import sim_time
from world_sim.conversions import Radioed, delivery_out, radio_delivery_to_msg

cells = st.lists(st.integers(-(2**31), 2**31 - 1), max_size=7)
frame_ids = st.text(alphabet="abcxyz/_", max_size=9)


@st.composite
def team_messages(draw):
    n_sensed, n_plan = draw(st.integers(0, 6)), draw(st.integers(0, 9))
    msg = TeamMessage(
        sender=draw(st.integers(0, 2**16 - 1)),
        seq=draw(st.integers(0, 2**32 - 1)),
        step=draw(st.integers(0, 2**32 - 1)),
        cell_x=draw(st.integers(-5, 60)),
        cell_y=draw(st.integers(-5, 60)),
        heading_deg=draw(st.sampled_from([0, 45, 315, -1])),
        sensed_x=list(range(n_sensed)),
        sensed_y=list(range(3, 3 + n_sensed)),
        sensed_target=[draw(st.integers(-1, 5)) for _ in range(n_sensed)],
        goal_x=draw(st.integers(0, 50)),
        goal_y=draw(st.integers(0, 50)),
        plan_x=list(range(n_plan)),
        plan_y=list(range(n_plan, 0, -1)),
        auth_tag=draw(st.lists(st.integers(0, 255), min_size=16, max_size=16)),
    )
    msg.header.frame_id = draw(frame_ids)
    msg.header.stamp.sec = draw(st.integers(0, 2**31 - 1))
    return msg


def plan_packet(n_cells: int) -> PlanPacket:
    # float64 fields: what follows the spliced messages may need 8-byte alignment
    threat = Threat(x=1.5, y=-2.25, radius=3.0, intensity=0.5)
    return PlanPacket(
        revision=3,
        planned_step=4,
        planning_ms=1.25,
        uav_ids=[0, 1],
        path_ends=[n_cells // 2, n_cells],
        cells_x=list(range(n_cells)),
        cells_y=list(range(n_cells)),
        threats=[threat],
    )


@st.composite
def deliveries(draw):
    delivery = RadioDelivery(step=draw(st.integers(0, 2**32 - 1)), receiver=draw(st.integers(0, 2**16 - 1)))
    delivery.header.frame_id = draw(frame_ids)
    delivery.messages = draw(st.lists(team_messages(), max_size=5))
    if draw(st.booleans()):
        ground = GroundReport(
            sender=4, seq=2, step=9, cell_x=1, cell_y=1, relayed=draw(st.lists(team_messages(), max_size=2))
        )
        ground.plan = [plan_packet(draw(st.integers(0, 5)))] if draw(st.booleans()) else []
        delivery.ground_reports = [ground]
    if draw(st.booleans()):
        delivery.transit_reports = [TransitReport(sender=1, x=0.5, y=7.0, heading_rad=0.1, arrived=True)]
    if draw(st.booleans()):
        delivery.news = [plan_packet(draw(st.integers(0, 4)))]
    delivery.phase = draw(st.integers(0, 3))
    delivery.auth_tag = draw(st.lists(st.integers(0, 255), min_size=16, max_size=16))
    return delivery


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(deliveries())
def test_spliced_delivery_is_the_delivery_at_its_exact_size(delivery):
    payloads = [bytes(serialize_message(m)) for m in delivery.messages]
    kept = list(delivery.messages)
    raw = splice.delivery_bytes(delivery, payloads)
    assert len(raw) == len(serialize_message(delivery))
    assert deserialize_message(raw, RadioDelivery) == delivery
    assert delivery.messages == kept  # set aside while the shell is serialized, then restored


@settings(max_examples=60, deadline=None)
@given(team_messages())
def test_exact_payload_is_relayed_as_received(msg):
    raw = bytes(serialize_message(msg))
    assert len(raw) == protocol.team_message_size(len(msg.sensed_x), len(msg.plan_x), msg.header.frame_id)
    assert splice.team_message_payload(raw, msg) is raw


def test_payload_with_trailing_bytes_is_serialized_anew():
    msg = TeamMessage(sender=3, plan_x=[1, 2], plan_y=[3, 4])
    raw = bytes(serialize_message(msg))
    padded = raw + b"\x07" * 8  # decodes to the same message, but would corrupt a delivery
    decoded = splice.deserialize(padded, TeamMessage)
    assert decoded == msg
    payload = splice.team_message_payload(padded, decoded)
    assert len(payload) == len(raw) and deserialize_message(payload, TeamMessage) == msg


def test_big_endian_payload_is_serialized_anew():
    # CDR_BE: stamp, frame_id "" (length 1: its NUL), a pad byte, sender, seq; the rest zeros
    body = struct.pack(">iII", 0, 0, 1) + b"\0\0" + struct.pack(">HI", 3, 1)
    big = b"\x00\x00\x00\x00" + body + b"\0" * (80 - len(body))
    decoded = splice.deserialize(big, TeamMessage)
    assert (decoded.sender, decoded.seq) == (3, 1)
    payload = splice.team_message_payload(big, decoded)
    assert payload[:4] == splice.CDR_LE and deserialize_message(payload, TeamMessage) == decoded


@pytest.mark.parametrize("raw", [b"", b"\x00\x01\x00\x00", b"\x00\x01\x00\x00\xff\xff\xff\x7f" + b"\0" * 12])
def test_bytes_that_are_no_team_message_are_refused_by_name(raw):
    with pytest.raises(ValueError, match=r"TeamMessage: .* bytes that do not deserialize"):
        splice.deserialize(raw, TeamMessage)


def test_relayed_messages_keep_their_identity_in_a_built_delivery():
    # The world maps each relayed message to its bytes by identity (world_node._relay).
    messages = [TeamMessage(sender=1), TeamMessage(sender=2)]
    delivery = RadioDelivery()
    delivery.messages = messages
    assert all(a is b for a, b in zip(delivery.messages, messages, strict=True))


# --- a UAV's side: reading a delivery without rclpy objects (uav_coop_ros.raw_delivery) ---------


def assert_view_is(view: raw_delivery.DeliveryView, msg: RadioDelivery) -> None:
    assert (view.step, view.receiver, view.phase) == (msg.step, msg.receiver, msg.phase)
    assert len(view.messages) == len(msg.messages)
    for seen, sent in zip(view.messages, msg.messages, strict=True):
        for name in raw_delivery.TeamMessageView.__slots__:
            assert getattr(seen, name) == getattr(sent, name), name


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(deliveries())
def test_a_delivery_of_reports_reads_as_rclpy_reads_it_and_others_are_left_to_rclpy(delivery):
    raw = bytes(serialize_message(delivery))
    view = raw_delivery.decode(raw)
    if delivery.ground_reports or delivery.transit_reports or delivery.news:
        assert view is None
    else:
        assert view is not None
        assert_view_is(view, deserialize_message(raw, RadioDelivery))


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.data())
def test_damaged_delivery_bytes_are_read_as_rclpy_reads_them_or_left_to_it(data):
    delivery = data.draw(deliveries())
    delivery.ground_reports, delivery.transit_reports, delivery.news = [], [], []
    damaged = damage(bytes(serialize_message(delivery)), data)
    view = raw_delivery.decode(damaged)
    if view is not None:  # it decided: rclpy must read the same delivery from the same bytes
        assert_view_is(view, deserialize_message(damaged, RadioDelivery))


# --- the world's side: what delivery_out publishes ----------------------------------------------


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    reports=st.lists(team_messages(), max_size=8),
    grounds=st.lists(st.integers(0, 9), max_size=2),
    news=st.booleans(),
    secret=st.sampled_from([None, bytes(range(32))]),
)
def test_the_world_s_delivery_bytes_are_the_delivery_of_the_messages_sealed(reports, grounds, news, secret):
    """delivery_out splices the reports' bytes into a shell in radio_delivery's order (sent
    step, then sender, stable) and seals it: the delivery rclpy would build of the objects,
    with the world's tag over those very bytes."""
    stamp, keys = sim_time(7, 1.0), Keyring(secret)
    ground = [GroundReport(sender=4, seq=s, step=s) for s in grounds]
    packet = plan_packet(5) if news else None
    payloads = [Radioed(m, bytes(serialize_message(m))) for m in reports] + ground
    raw = delivery_out(keys, uav_role(2), 7, 2, payloads, stamp, 0, packet)
    assert keys.verify_bytes(raw, RadioDelivery, uav_role(2))
    assert not Keyring(bytes(32)).verify_bytes(raw, RadioDelivery, uav_role(2)) or secret is None
    expected = radio_delivery_to_msg(7, 2, [*reports, *ground], stamp, 0, packet)
    got = deserialize_message(raw, RadioDelivery)
    got.auth_tag = expected.auth_tag
    assert got == expected
