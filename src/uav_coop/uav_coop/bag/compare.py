"""Two bags of one mission, message for message.

:func:`differences` decodes both bags and compares them topic by topic: the same topics, and
on each the same messages in the same order, field by field (``log_time`` included). What
no two runs share is left out (:data:`NOT_COMPARED_FIELDS`, anywhere in a message, all
but the last message of the :data:`LAST_ONLY_TOPICS`, and the start-up handshake's probes
and answers); :mod:`uav_coop.bag.record` says why.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from uav_coop import protocol
from uav_coop.bag.rosbag2 import read_info, read_messages

__all__ = ["LAST_ONLY_TOPICS", "NOT_COMPARED_FIELDS", "differences", "plain", "topic_messages"]

#: Fields that differ between any two runs: the tags (each mission has its own key; the
#: in-process run has none) and wall-clock planning times.
NOT_COMPARED_FIELDS = frozenset({"auth_tag", "planning_ms"})
#: Topics published on the wall clock (about once a second): only their last message, the
#: one at the mission's end, is compared.
LAST_ONLY_TOPICS = frozenset({"diagnostics"})
#: Where the start-up handshake travels (``protocol.PHASE_JOIN``): its messages are left out.
JOIN_TOPICS = ("/observation", "/command", "ground/radio_in", "ground/radio_out")


def plain(value: Any) -> Any:
    """A decoded message as plain data (dicts, lists, numbers, strings), the fields of
    :data:`NOT_COMPARED_FIELDS` left out."""
    slots = getattr(type(value), "__slots__", None)
    if slots and not isinstance(value, (bytes, str)):
        return {name: plain(getattr(value, name)) for name in slots if name not in NOT_COMPARED_FIELDS}
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    if isinstance(value, (bytes, bytearray)):
        return list(value)
    return value


def topic_messages(path: str | Path) -> dict[str, list[tuple[int, Any]]]:
    """Each topic's ``(log_time_ns, message as plain data)`` in the order recorded, the topic
    names relative to the recording's namespace."""
    ns = read_info(path).custom_data.get("namespace", "/").rstrip("/") + "/"
    out: dict[str, list[tuple[int, Any]]] = {}
    for m in read_messages(path):
        name = m.topic[len(ns) :] if m.topic.startswith(ns) else m.topic
        message = plain(m.message)
        if name.endswith(JOIN_TOPICS) and isinstance(message, dict) and message.get("phase") == protocol.PHASE_JOIN:
            continue  # the start-up handshake: as many probes as the start-up took, no mission's
        out.setdefault(name, []).append((m.log_time_ns, message))
    for name in LAST_ONLY_TOPICS & out.keys():
        out[name] = out[name][-1:]
    return out


def _first_difference(a: Any, b: Any, where: str) -> str | None:
    if isinstance(a, dict) and isinstance(b, dict):
        for key in sorted(a.keys() | b.keys()):
            if key not in a or key not in b:
                return f"{where}.{key}: only in {'the first' if key in a else 'the second'}"
            found = _first_difference(a[key], b[key], f"{where}.{key}")
            if found:
                return found
        return None
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            return f"{where}: {len(a)} against {len(b)} elements"
        for k, (x, y) in enumerate(zip(a, b, strict=True)):
            found = _first_difference(x, y, f"{where}[{k}]")
            if found:
                return found
        return None
    return None if a == b else f"{where}: {a!r} against {b!r}"


def differences(first: str | Path, second: str | Path, limit: int = 20) -> list[str]:
    """Where two bags differ (at most ``limit`` lines, the first difference of each topic);
    empty: the same messages on the same topics."""
    a, b = topic_messages(first), topic_messages(second)
    out = [f"{t}: only in {'the first' if t in a else 'the second'}" for t in sorted(a.keys() ^ b.keys())]
    for topic in sorted(a.keys() & b.keys()):
        xs, ys = a[topic], b[topic]
        if len(xs) != len(ys):
            out.append(f"{topic}: {len(xs)} against {len(ys)} messages")
            continue
        for k, ((tx, mx), (ty, my)) in enumerate(zip(xs, ys, strict=True)):
            found = None if tx == ty else f"{topic}[{k}]: log time {tx} against {ty}"
            found = found or _first_difference(mx, my, f"{topic}[{k}]")
            if found:
                out.append(found)
                break
    return out[:limit]
