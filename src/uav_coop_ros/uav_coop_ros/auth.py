"""Message authentication at the application layer.

The Fast DDS in the wheels is built without DDS Security, and rclpy's ``MessageInfo`` names
no publisher, so anyone on a ROS domain can publish on any topic, under any claimed id. Each
mission therefore has a secret (``run_mission.sh`` makes one; ``start_*.sh --key-file F``
passes it on), and every control message ends with ``auth_tag``: the first 16 bytes of an
HMAC-SHA256 under the key of the link it travels. The lock-step's types (``BYTE_SIGNED``:
observations, commands, each UAV's TeamMessage and each RadioDelivery, whose reports made
the per-step work grow as m²) are tagged over their serialized bytes as sent, in C
(``hmac.digest``): the world checks each sender's tag once over the bytes as they arrive and
seals each delivery over its bytes, which a UAV checks once before it decodes a byte. The
other types (status, heartbeat, plans, the station's reports and the transit's) are tagged
over their fields in a canonical encoding: their CDR cannot serve as it is, since Fast CDR
leaves alignment padding unwritten, so two serializations of one message differ, and their
nodes hear them as messages, not bytes. Keys
are derived from the secret per team (the nodes' namespace) and role (``uav/N``, ``ground``,
``status``, ``plan``: the link), so a tag binds the team, the link, the step and every field.

What it protects against: messages from nodes without the mission's secret (another
mission on the domain, a stray or hostile publisher), forged ids, altered fields, and
replays from other missions and other teams (one key file shared by two teams included);
replays within the mission are refused by the step rules (steps only move forward) and, for
the heartbeat, by its sequence. What it does not: eavesdropping (nothing is encrypted), flooding
(refusals are counted and cost a verification each), and a node that holds the secret.
"""

from __future__ import annotations

import hashlib
import hmac
import struct
from typing import Any

import numpy as np
from rclpy.serialization import deserialize_message, serialize_message

from uav_coop_msgs.msg import Command, Observation, RadioDelivery, TeamMessage

# The key files live in keyfile.py (no NumPy or rclpy: run_mission.sh makes a key cheaply);
# re-exported here, where the nodes and tests have always found them.
from uav_coop_ros.keyfile import KeyFileError as KeyFileError
from uav_coop_ros.keyfile import new_key_file as new_key_file
from uav_coop_ros.keyfile import read_key_file as read_key_file

TAG_BYTES = 16
#: Tagged over their serialized bytes (:meth:`Keyring.sign_bytes`, :meth:`Keyring.verify_bytes`).
BYTE_SIGNED = (Observation, Command, TeamMessage, RadioDelivery)
_CDR_HEADER = 4  # the encapsulation header before a CDR body
ZERO_TAG = [0] * TAG_BYTES  # a uint8[16] field takes a list of ints (it holds a numpy array)


_SCALARS = {
    "boolean": "?",
    "octet": "B",
    "byte": "B",
    "char": "B",
    "uint8": "B",
    "int8": "b",
    "uint16": "H",
    "int16": "h",
    "uint32": "I",
    "int32": "i",
    "uint64": "Q",
    "int64": "q",
    "float": "f",
    "double": "d",
}
_ENCODERS: dict[type, list[tuple[str, Any]]] = {}


def _element(kind: str) -> tuple[str, int | None]:
    """``sequence<int32>``/``sequence<T, 4>`` -> its element type; ``uint8[16]`` too."""
    if kind.startswith("sequence<"):
        return kind[len("sequence<") : -1].split(",")[0].strip(), None
    name, size = kind[:-1].split("[")
    return name, int(size)


def _encoder(kind: str) -> Any:
    if kind in _SCALARS:
        fmt = "<" + _SCALARS[kind]
        return lambda v, out: out.append(struct.pack(fmt, v))
    if kind == "string":
        return lambda v, out: out.append(struct.pack("<I", len(b := v.encode())) + b)
    if kind.startswith("sequence<") or kind.endswith("]"):
        element, _ = _element(kind)
        if element in _SCALARS:
            dtype = np.dtype("<" + _SCALARS[element]) if element != "boolean" else np.dtype("?")

            def array(v: Any, out: list[bytes]) -> None:
                data = np.asarray(v, dtype=dtype).tobytes()
                out.append(struct.pack("<I", len(v)) + data)

            return array

        def messages(v: Any, out: list[bytes]) -> None:
            out.append(struct.pack("<I", len(v)))
            for item in v:
                _encode(item, out)

        return messages
    return _encode


def _encode(msg: Any, out: list[bytes], skip: str = "") -> None:
    plan = _ENCODERS.get(type(msg))
    if plan is None:
        plan = [(name, _encoder(kind)) for name, kind in msg.get_fields_and_field_types().items()]
        _ENCODERS[type(msg)] = plan
    for name, encode in plan:
        if name != skip:
            encode(getattr(msg, name), out)


def canonical(msg: Any) -> bytes:
    """``msg``'s type and every field but its own ``auth_tag``, in one fixed little-endian
    encoding: what the tag of a type not in ``BYTE_SIGNED`` covers."""
    out = [type(msg).__module__.encode(), b".", type(msg).__name__.encode(), b"\0"]
    _encode(msg, out, skip="auth_tag")
    return b"".join(out)


class Keyring:
    """The keys one node uses, derived from the mission secret and its team (the node's
    namespace, ``/`` or ``/NAME``); without a secret every tag is zeros and every message
    passes (a mission run without a key). Two teams given one key file still have keys of
    their own: a message of one team replayed on the other's topics is refused."""

    def __init__(self, secret: bytes | None, team: str = "/") -> None:
        self.secret, self.team = secret, team
        self._keys: dict[str, bytes] = {}

    @classmethod
    def from_parameter(cls, key_file: str, team: str) -> Keyring:
        return cls(read_key_file(key_file) if key_file else None, team)

    @property
    def enabled(self) -> bool:
        return self.secret is not None

    def key(self, role: str) -> bytes:
        if self.secret is None:
            return b""
        if role not in self._keys:
            label = b"uav_coop\0" + self.team.encode() + b"\0" + role.encode()
            self._keys[role] = hmac.new(self.secret, label, hashlib.sha256).digest()
        return self._keys[role]

    def _tag(self, msg: Any, role: str) -> bytes:
        if isinstance(msg, BYTE_SIGNED):
            raise TypeError(f"a {type(msg).__name__} is tagged over its bytes: sign_bytes / verify_bytes")
        return hmac.new(self.key(role), canonical(msg), hashlib.sha256).digest()[:TAG_BYTES]

    def sign(self, msg: Any, role: str) -> Any:
        """``msg`` with its tag for ``role``'s link (zeros without a secret); returns ``msg``."""
        msg.auth_tag = list(self._tag(msg, role)) if self.secret is not None else ZERO_TAG
        return msg

    def verify(self, msg: Any, role: str) -> bool:
        """Whether ``msg`` carries a valid tag for ``role``'s link (always, without a secret)."""
        if self.secret is None:
            return True
        return hmac.compare_digest(bytes(bytearray(msg.auth_tag)), self._tag(msg, role))

    def _bytes_tag(self, raw: bytes, msg_type: Any, role: str) -> bytes:
        body = memoryview(raw)[: len(raw) - TAG_BYTES]
        return hmac.digest(self.key(role), _label(msg_type) + body, "sha256")[:TAG_BYTES]

    def seal(self, raw: bytes, msg_type: Any, role: str) -> bytes:
        """``raw`` (a serialized ``msg_type``, one of ``BYTE_SIGNED``, whose last field is its
        tag) with the tag for ``role``'s link over every byte before it (zeros without a secret)."""
        if len(raw) < _CDR_HEADER + TAG_BYTES:
            raise ValueError(f"{msg_type.__name__}: {len(raw)} bytes hold no tag")
        tag = self._bytes_tag(raw, msg_type, role) if self.secret is not None else bytes(TAG_BYTES)
        return b"".join((memoryview(raw)[: len(raw) - TAG_BYTES], tag))

    def sign_bytes(self, msg: Any, role: str) -> bytes:
        """``msg`` serialized and sealed for ``role``'s link: the bytes to publish."""
        return self.seal(bytes(serialize_message(msg)), type(msg), role)

    def verify_bytes(self, raw: bytes, msg_type: Any, role: str) -> bool:
        """Whether ``raw``, as it arrived, ends with a valid tag for ``role``'s link over the
        bytes before it (always, without a secret)."""
        if self.secret is None:
            return True
        if len(raw) < _CDR_HEADER + TAG_BYTES:
            return False
        return hmac.compare_digest(memoryview(raw)[len(raw) - TAG_BYTES :], self._bytes_tag(raw, msg_type, role))

    def opened(self, raw: bytes, msg_type: Any, role: str, who: str) -> Any:
        """``raw`` checked (:meth:`verify_bytes`), then deserialized; ``ValueError`` naming
        what is wrong (not ``who``'s tag, or bytes that are no ``msg_type``)."""
        if not self.verify_bytes(raw, msg_type, role):
            raise ValueError(f"auth_tag: not this mission's {who}")
        try:
            return deserialize_message(raw, msg_type)
        except Exception as exc:  # rclpy raises a bare RuntimeError (or worse) on bad bytes
            raise ValueError(f"{msg_type.__name__}: {len(raw)} bytes that do not deserialize ({exc})") from None


def _label(msg_type: Any) -> bytes:
    """What a bytes tag covers first: the type, so that one type's tag fits no other."""
    return f"{msg_type.__module__}.{msg_type.__name__}\0".encode()


def uav_role(uav_id: int) -> str:
    return f"uav/{uav_id}"


GROUND_ROLE = "ground"
STATUS_ROLE = "status"  # MissionStatus, world -> everyone
PLAN_ROLE = "plan"  # the station's latched ReferencePlan -> UAVs
