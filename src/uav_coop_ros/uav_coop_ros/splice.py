"""Relaying serialized TeamMessages as bytes (the world's raw relay).

The world hears each UAV's ``radio_out`` as serialized CDR (a ``raw=True`` subscription) and
copies those bytes, unchanged, into every ``RadioDelivery`` the channel lets them into,
instead of having rclpy convert each nested message back from Python objects for every
receiver (with 16 UAVs that was 240 nested conversions a step, on the world's critical path).

Why splicing is exact: a TeamMessage's widest field is 4 bytes and its CDR body is a
multiple of 4 long (``protocol.team_message_size``), so its body placed at any 4-aligned
offset encodes the same as when rclpy serializes it there. What follows the ``messages``
sequence (ground reports, transit reports, news: these may hold 8-byte floats) sits at the
same offset modulo 8 as in the shell it is cut from: the shell carries an empty sequence
when the spliced bodies add up to a multiple of 8, and one filler TeamMessage of 4 modulo 8
bytes otherwise. The result is byte for byte what rclpy would send, except for alignment
padding, which Fast CDR leaves unwritten in either case (``tests/ros/test_splice.py``).
"""

from __future__ import annotations

import struct
from collections.abc import Sequence
from typing import Any

from rclpy.serialization import deserialize_message, serialize_message

from uav_coop import protocol
from uav_coop_msgs.msg import RadioDelivery, TeamMessage

#: The encapsulation header of little-endian plain CDR (XCDR1), as Fast DDS sends ROS 2 data.
CDR_LE = b"\x00\x01\x00\x00"


def _filler() -> tuple[TeamMessage, int]:
    """A TeamMessage whose CDR body is 4 modulo 8 bytes long, and that length."""
    for frame_chars in range(8):  # every 4 more characters add 4 bytes
        msg = TeamMessage()
        msg.header.frame_id = "f" * frame_chars
        size = len(serialize_message(msg)) - len(CDR_LE)
        if size % 8 == 4:
            return msg, size
    raise AssertionError("no TeamMessage of 4 modulo 8 bytes")


_FILLER: tuple[TeamMessage, int] | None = None


def team_message_payload(raw: bytes, msg: TeamMessage) -> bytes:
    """The bytes of ``msg`` (deserialized from ``raw``) that a delivery can carry as they are:
    ``raw`` itself when it is exactly what rclpy would send for ``msg`` (little-endian CDR
    of its exact size), else ``msg`` serialized anew (a big-endian publisher, trailing bytes:
    anyone on the domain can publish)."""
    exact = protocol.team_message_size(len(msg.sensed_x), len(msg.plan_x), msg.header.frame_id)
    if len(raw) == exact and raw[: len(CDR_LE)] == CDR_LE:
        return raw
    return bytes(serialize_message(msg))


def delivery_bytes(delivery: RadioDelivery, payloads: Sequence[bytes]) -> bytes:
    """``delivery`` serialized with ``payloads`` (serialized TeamMessages, encapsulation
    header included, in ``delivery.messages``' order) as its messages. ``delivery.messages``
    is set aside meanwhile and restored; its other fields are serialized by rclpy."""
    global _FILLER
    bodies = [p[len(CDR_LE) :] for p in payloads]
    inserted = sum(len(b) for b in bodies)
    if any(len(b) % 4 for b in bodies):
        raise ValueError("a spliced TeamMessage body is not a multiple of 4 bytes")
    kept = delivery.messages
    if inserted % 8 == 0:
        delivery.messages, cut = [], 0
    else:
        if _FILLER is None:
            _FILLER = _filler()
        delivery.messages, cut = [_FILLER[0]], _FILLER[1]
    try:
        shell = serialize_message(delivery)
    finally:
        delivery.messages = kept
    at = protocol.radio_delivery_messages_offset(delivery.header.frame_id)
    return b"".join((shell[:at], struct.pack("<I", len(bodies)), *bodies, shell[at + 4 + cut :]))


def deserialize(raw: bytes, msg_type: Any) -> Any:
    """``raw`` as a ``msg_type`` message; ``ValueError`` naming the type if it is not one
    (a truncated or garbled payload: with ``raw=True`` nothing has checked it yet)."""
    try:
        return deserialize_message(raw, msg_type)
    except Exception as exc:  # rclpy raises a bare RuntimeError (or worse) on bad bytes
        raise ValueError(f"{msg_type.__name__}: {len(raw)} bytes that do not deserialize ({exc})") from None
