"""Conversions of the shared ROS tools (recorder, replay, live view): rclpy QoS profiles to
and from the core's :class:`uav_coop.bag.rosbag2.Qos`, and a topic's message class."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from uav_coop.bag.rosbag2 import Qos
from uav_coop.protocol import QosSpec
from uav_coop_ros.node_tools import qos_profile

#: What a recorder's or a viewer's reader keeps queued: enough for a burst of lock-step
#: messages (one per UAV and step) while the recorder writes.
READER_DEPTH = 1000
_INFINITE_NS = 2**63 - 1


def qos_from_profile(profile: QoSProfile) -> Qos:
    """A publisher's offered profile (as the graph reports it) as the core's Qos."""
    lease_ns = profile.liveliness_lease_duration.nanoseconds
    return Qos(
        reliable=profile.reliability == ReliabilityPolicy.RELIABLE,
        transient_local=profile.durability == DurabilityPolicy.TRANSIENT_LOCAL,
        depth=max(1, int(profile.depth)),
        liveliness_lease_s=None if lease_ns in (0, _INFINITE_NS) or lease_ns >= 2**62 else lease_ns / 1e9,
    )


def reader_profile(offered: Sequence[Qos]) -> QoSProfile:
    """The profile that matches every one of these publishers and misses none of their
    messages: RELIABLE only if all offer it, TRANSIENT_LOCAL (their history) only if all
    offer it (a transient-local reader does not match a volatile writer), a deep queue."""
    reliable = bool(offered) and all(q.reliable for q in offered)
    latched = bool(offered) and all(q.transient_local for q in offered)
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=READER_DEPTH,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
    )


def publisher_profile(qos: Qos) -> QoSProfile:
    """What a replay publishes a recorded topic with: the recorded publishers' profile (a
    latched topic stays latched), built as the nodes build theirs."""
    return qos_profile(QosSpec(qos.reliable, qos.transient_local, qos.depth, qos.liveliness_lease_s))


def message_class(type_name: str) -> Any:
    """The Python class of ``pkg/msg/Type``; ValueError naming it if it is not installed."""
    import importlib

    parts = type_name.split("/")
    if len(parts) != 3 or parts[1] != "msg" or not all(p.isidentifier() for p in parts):
        raise ValueError(f"{type_name!r} is not a message type name (pkg/msg/Type)")
    try:
        return getattr(importlib.import_module(f"{parts[0]}.msg"), parts[2])
    except (AttributeError, ImportError) as exc:
        raise ValueError(f"message type {type_name} is not installed here ({exc})") from None


_ELEMENT_CLASSES: dict[tuple[type, str], Any] = {}


def _element_class(cls: type, name: str) -> Any:
    """The message class of the elements of ``cls``'s sequence (or array) field ``name``."""
    key = (cls, name)
    if key not in _ELEMENT_CLASSES:
        from rosidl_parser.definition import AbstractNestedType, NamespacedType

        slot = cls.SLOT_TYPES[cls.__slots__.index(f"_{name}")]  # type: ignore[attr-defined]
        value = slot.value_type if isinstance(slot, AbstractNestedType) else slot
        if not isinstance(value, NamespacedType):
            raise TypeError(f"{cls.__name__}.{name} holds no messages")
        _ELEMENT_CLASSES[key] = message_class("/".join((*value.namespaces, value.name)))
    return _ELEMENT_CLASSES[key]


def fill(msg: Any, values: dict[str, Any]) -> Any:
    """Set ``msg``'s fields from a :mod:`uav_coop.sim.wire` dict (nested dicts for nested
    messages, lists of dicts for sequences of them; anything else is set as it is, e.g.
    messages relayed as received). Returns ``msg``."""
    cls = type(msg)
    for name, value in values.items():
        if isinstance(value, dict):
            fill(getattr(msg, name), value)
        elif isinstance(value, list) and value and isinstance(value[0], dict):
            element = _element_class(cls, name)
            setattr(msg, name, [fill(element(), v) if isinstance(v, dict) else v for v in value])
        else:
            setattr(msg, name, value)
    return msg


def to_msg(cls: Any, values: dict[str, Any]) -> Any:
    """A new ``cls`` message with the fields of a :mod:`uav_coop.sim.wire` dict."""
    return fill(cls(), values)


def wire_stamp(stamp: Any) -> dict[str, int]:
    """A ``builtin_interfaces/Time`` message as the wire builders take it."""
    return {"sec": int(stamp.sec), "nanosec": int(stamp.nanosec)}
