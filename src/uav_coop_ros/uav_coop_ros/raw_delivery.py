"""Reading a serialized RadioDelivery without building rclpy objects (a UAV's raw radio_in).

A UAV hears one delivery per step holding its teammates' reports. Deserializing it with
rclpy builds a TeamMessage, a Header and a Time object per report; with 16 UAVs that was most
of a UAV's time per step (``tests/bench/results/relay.md``). :func:`decode` reads the CDR
directly into plain views of the same fields (``array.array`` sequences, as rclpy gives them).
The caller has checked the delivery's tag over the same bytes first
(``Keyring.verify_bytes``): nothing here is read from bytes the world did not seal.

It decides only the common case it can read exactly: little-endian CDR, UAV reports only
(no ground reports, transit reports or news), every byte accounted for. Anything else, well
formed or not, returns ``None`` and the caller deserializes with rclpy as before, so what is
taken or refused is rclpy's decision in every case this module is unsure of
(``tests/ros/test_raw_delivery.py`` checks both paths agree).
"""

from __future__ import annotations

import struct
import sys
from array import array
from dataclasses import dataclass

_CDR_LE = b"\x00\x01\x00\x00"
_LITTLE = sys.byteorder == "little"  # array.array reads the machine's byte order
_U32 = struct.Struct("<I")
_STEP_RECEIVER = struct.Struct("<IH")
_U16 = struct.Struct("<H")
_SEQ_TO_CELL = struct.Struct("<IIii")  # seq, step, cell_x, cell_y
_I16 = struct.Struct("<h")
_GOAL = struct.Struct("<ii")


class _NotHere(Exception):
    """Not a delivery this reader decides: rclpy does."""


@dataclass(frozen=True, slots=True)
class TeamMessageView:
    """The fields of one relayed ``uav_coop_msgs/TeamMessage`` a receiver reads."""

    sender: int
    seq: int
    step: int
    cell_x: int
    cell_y: int
    heading_deg: int
    sensed_x: array  # type: ignore[type-arg]
    sensed_y: array  # type: ignore[type-arg]
    sensed_target: array  # type: ignore[type-arg]
    goal_x: int
    goal_y: int
    plan_x: array  # type: ignore[type-arg]
    plan_y: array  # type: ignore[type-arg]


@dataclass(frozen=True, slots=True)
class DeliveryView:
    """A ``uav_coop_msgs/RadioDelivery`` of UAV reports only, as read from its bytes."""

    step: int
    receiver: int
    phase: int
    messages: tuple[TeamMessageView, ...]
    ground_reports: tuple[()] = ()
    transit_reports: tuple[()] = ()
    news: tuple[()] = ()


class _Reader:
    def __init__(self, raw: bytes) -> None:
        self.raw = raw
        self.pos = len(_CDR_LE)  # CDR aligns from the body's start, after the header

    def take(self, size: int, align: int = 1) -> int:
        """The offset of the next ``size`` bytes, aligned to ``align``; moves past them."""
        self.pos += -(self.pos - len(_CDR_LE)) % align
        start, self.pos = self.pos, self.pos + size
        if self.pos > len(self.raw):
            raise _NotHere
        return start

    def header(self) -> None:
        """std_msgs/Header: checked (a NUL-ended UTF-8 frame_id), not kept."""
        self.take(8, 4)
        (length,) = _U32.unpack_from(self.raw, self.take(4, 4))
        at = self.take(length)
        text = self.raw[at : at + length - 1]
        if length < 1 or self.raw[at + length - 1] != 0 or b"\0" in text:
            raise _NotHere
        text.decode()  # UnicodeDecodeError is a ValueError: caught as not here

    def sequence(self, typecode: str, size: int) -> array:  # type: ignore[type-arg]
        """A sequence of ``size``-byte numbers (count and data contiguous in CDR: the data
        of a non-empty one is aligned once the 4-byte count is)."""
        raw, pos = self.raw, self.pos + (-self.pos & 3)
        (count,) = _U32.unpack_from(raw, pos)
        end = pos + 4 + count * size
        if end > len(raw):
            raise _NotHere
        values = array(typecode)
        values.frombytes(raw[pos + 4 : end])
        self.pos = end
        return values

    def team_message(self) -> TeamMessageView:
        # The body starts at offset 4, so aligning the offset in the buffer aligns it in the
        # body. Fixed fields are read in runs; a short buffer ends in struct.error (caught).
        self.header()
        raw, pos = self.raw, self.pos + (self.pos & 1)
        (sender,) = _U16.unpack_from(raw, pos)
        pos += 2 + (-(pos + 2) & 3)
        seq, step, cell_x, cell_y = _SEQ_TO_CELL.unpack_from(raw, pos)  # 4-aligned after sender
        (heading,) = _I16.unpack_from(raw, pos + 16)
        self.pos = pos + 18
        sensed_x = self.sequence("i", 4)
        sensed_y = self.sequence("i", 4)
        targets = self.sequence("h", 2)
        pos = self.pos + (-self.pos & 3)
        goal_x, goal_y = _GOAL.unpack_from(raw, pos)
        self.pos = pos + 8
        plan_x = self.sequence("i", 4)
        plan_y = self.sequence("i", 4)
        self.take(16)  # the sender's tag: the world checked it as it came
        return TeamMessageView(
            sender, seq, step, cell_x, cell_y, heading, sensed_x, sensed_y, targets, goal_x, goal_y, plan_x, plan_y
        )


def decode(raw: bytes) -> DeliveryView | None:
    """``raw`` (a serialized RadioDelivery) as a :class:`DeliveryView`, or ``None`` when this
    reader does not decide it (deserialize it with rclpy)."""
    if not _LITTLE or raw[: len(_CDR_LE)] != _CDR_LE:
        return None
    reader = _Reader(raw)
    try:
        reader.header()
        at = reader.take(_STEP_RECEIVER.size, 4)  # step, then receiver at a 2-aligned offset
        step, receiver = _STEP_RECEIVER.unpack_from(raw, at)
        (count,) = _U32.unpack_from(raw, reader.take(4, 4))
        if count > len(raw) // 64:  # a TeamMessage body is longer than 64 bytes
            return None
        messages = tuple(reader.team_message() for _ in range(count))
        (ground,) = _U32.unpack_from(raw, reader.take(4, 4))
        phase = raw[reader.take(1)]
        (transit,) = _U32.unpack_from(raw, reader.take(4, 4))
        (news,) = _U32.unpack_from(raw, reader.take(4, 4))
        reader.take(16)  # the delivery's tag, checked by the caller
    except (_NotHere, ValueError, struct.error):
        return None
    if ground or transit or news or reader.pos != len(raw):
        return None
    return DeliveryView(step, receiver, phase, messages)
