"""ROS 2 message definitions, read from the installed interface packages, without ROS.

A bag names each topic's type and stores its *complete* definition (the type's ``.msg``
text followed by every type it uses, recursively), the ``ros2msg`` encoding that rosbag2
writes and that decoders (``mcap-ros2-support``, ``rosbags``, Foxglove) read: each
dependency after a line of 80 ``=`` and a line ``MSG: pkg/msg/Type``. The ``.msg`` files
and their RIHS01 type hashes (``Type.json``) are looked up in ``share/<pkg>/msg`` of every
prefix on ``AMENT_PREFIX_PATH`` (what ``ros2_ws/env.sh`` sets), then of this interpreter's
prefix (the venv that holds the ROS wheels).
"""

from __future__ import annotations

import json
import os
import re
import sys
from functools import cache
from pathlib import Path

__all__ = [
    "MsgDefError",
    "complete_definition",
    "field_types",
    "normalize_type",
    "stamp_layout",
    "stamp_ns",
    "type_hash",
]

SEPARATOR = "=" * 80
#: Field types that are not messages (rosidl's primitives).
_INTEGERS = (f"{sign}int{bits}" for sign in ("", "u") for bits in (8, 16, 32, 64))
PRIMITIVES = frozenset(("bool", "byte", "char", "float32", "float64", "string", "wstring", *_INTEGERS))
_TYPE = re.compile(r"^([A-Za-z_][\w/]*)(?:<=\d+)?(\[[^\]]*\])?$")


def _fields(text: str) -> list[tuple[str, bool]]:
    """The fields of a ``.msg`` text as (base type, is a sequence or array), constants left
    out (``type NAME=value``: two words before the ``=``)."""
    out = []
    for raw in text.splitlines():
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        if "=" in line and len(line.split("=", 1)[0].split()) == 2:
            continue  # a constant
        words = line.split()
        match = _TYPE.match(words[0]) if len(words) >= 2 else None
        if match:
            out.append((match.group(1), match.group(2) is not None))
    return out


class MsgDefError(LookupError):
    """A message type that no installed interface package defines."""


def normalize_type(name: str) -> str:
    """``pkg/Type`` or ``pkg/msg/Type`` as ``pkg/msg/Type``; a malformed name is refused."""
    parts = name.split("/")
    if len(parts) == 2:
        parts = [parts[0], "msg", parts[1]]
    if len(parts) != 3 or parts[1] != "msg" or not all(re.fullmatch(r"[A-Za-z_]\w*", p) for p in parts):
        raise MsgDefError(f"{name!r} is not a message type name (pkg/msg/Type)")
    return "/".join(parts)


def _prefixes() -> list[Path]:
    found = [Path(p) for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    return [*found, Path(sys.prefix)]


@cache
def _find(type_name: str, suffix: str) -> Path:
    pkg, _, name = normalize_type(type_name).split("/")
    for prefix in _prefixes():
        path = prefix / "share" / pkg / "msg" / f"{name}{suffix}"
        if path.is_file():
            return path
    raise MsgDefError(
        f"no installed definition of {type_name} ({pkg}/msg/{name}{suffix} under AMENT_PREFIX_PATH"
        " or this Python's prefix); source ros2_ws/env.sh or run ros2_ws/setup.sh"
    )


def _text(type_name: str) -> str:
    return _find(type_name, ".msg").read_text()


def field_types(type_name: str) -> list[str]:
    """The message types ``type_name``'s fields use directly, as ``pkg/msg/Type``, in order."""
    pkg = normalize_type(type_name).split("/")[0]
    out: list[str] = []
    for base, _ in _fields(_text(type_name)):
        if base in PRIMITIVES:
            continue
        if base == "Header":  # ROS 1 habit rosidl still accepts
            base = "std_msgs/Header"
        full = normalize_type(base if "/" in base else f"{pkg}/{base}")
        if full not in out:
            out.append(full)
    return out


@cache
def complete_definition(type_name: str) -> str:
    """The ``ros2msg`` complete definition of ``type_name`` (rosbag2's format: its own text,
    then each type it depends on once, depth first, after a separator and a ``MSG:`` line)."""
    root = normalize_type(type_name)
    seen = [root]
    stack = list(reversed(field_types(root)))
    while stack:
        dep = stack.pop()
        if dep in seen:
            continue
        seen.append(dep)
        stack.extend(reversed(field_types(dep)))
    parts = [_text(root).rstrip("\n")]
    for dep in seen[1:]:
        parts.append(f"{SEPARATOR}\nMSG: {dep}\n{_text(dep).rstrip(chr(10))}")
    return "\n".join(parts) + "\n"


@cache
def type_hash(type_name: str) -> str:
    """The type's RIHS01 hash (what Jazzy's graph and rosbag2's metadata carry), from the
    type description rosidl installs beside the ``.msg``; '' when it installed none."""
    full = normalize_type(type_name)
    try:
        data = json.loads(_find(full, ".json").read_text())
    except (MsgDefError, ValueError):
        return ""
    for entry in data.get("type_hashes", []):
        if entry.get("type_name") == full:
            return str(entry.get("hash_string", ""))
    return ""


#: How a message's simulated time is read from its CDR bytes (after the 4-byte
#: encapsulation header): ``"stamp"``: it begins with a Header or a Time (sec, nanosec at
#: byte 4); ``"first_element"``: it begins with a sequence of such messages (its length at
#: byte 4, the first element's stamp at byte 8); ``""``: it carries no time of its own.
STAMPED = ("std_msgs/msg/Header", "builtin_interfaces/msg/Time")


@cache
def stamp_layout(type_name: str) -> str:
    """Where the sim time sits in a message of ``type_name`` (see :data:`STAMPED`)."""
    full = normalize_type(type_name)
    for base, sequence in _fields(_text(full))[:1]:
        pkg = full.split("/")[0]
        if base in PRIMITIVES:
            return ""
        base = "std_msgs/Header" if base == "Header" else base
        first = normalize_type(base if "/" in base else f"{pkg}/{base}")
        if first in STAMPED:
            return "" if sequence else "stamp"
        if sequence and stamp_layout(first) == "stamp":
            return "first_element"
        return ""
    return ""


def stamp_ns(layout: str, data: bytes | memoryview) -> int | None:
    """The sim time (ns) a serialized message carries (see :func:`stamp_layout`); None if it
    carries none. Little-endian CDR only (what every ROS 2 middleware sends on x86 and ARM)."""
    buf = memoryview(data)
    if len(buf) < 4 or buf[1] not in (0x01, 0x03):  # CDR_LE / PL_CDR_LE
        return None
    at = 4 if layout == "stamp" else 8 if layout == "first_element" else -1
    if at < 0 or len(buf) < at + 8:
        return None
    if layout == "first_element" and int.from_bytes(buf[4:8], "little") == 0:
        return None
    sec = int.from_bytes(buf[at : at + 4], "little", signed=True)
    nanosec = int.from_bytes(buf[at + 4 : at + 8], "little")
    if sec < 0 or nanosec >= 1_000_000_000:
        return None
    return sec * 1_000_000_000 + nanosec
