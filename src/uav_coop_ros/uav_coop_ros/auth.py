"""Message authentication at the application layer.

The Fast DDS in the wheels is built without DDS Security, and rclpy's ``MessageInfo`` names
no publisher, so anyone on a ROS domain can publish on any topic, under any claimed id. Each
mission therefore has a secret (``run_mission.sh`` makes one; ``start_*.sh --key-file F``
passes it on), and every control message ends with ``auth_tag``: the first 16 bytes of an
HMAC-SHA256 over the message's fields in a canonical encoding (not its CDR serialization,
whose alignment padding is not deterministic), under the key of the link it travels. Keys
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

import contextlib
import hashlib
import hmac
import os
import secrets
import stat
import struct
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

TAG_BYTES = 16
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


#: id(message) -> (the message, its encoding): nested messages already encoded.
Memo = dict[int, tuple[Any, bytes]]


def _encoder(kind: str) -> Any:
    if kind in _SCALARS:
        fmt = "<" + _SCALARS[kind]
        return lambda v, out, memo: out.append(struct.pack(fmt, v))
    if kind == "string":
        return lambda v, out, memo: out.append(struct.pack("<I", len(b := v.encode())) + b)
    if kind.startswith("sequence<") or kind.endswith("]"):
        element, _ = _element(kind)
        if element in _SCALARS:
            dtype = np.dtype("<" + _SCALARS[element]) if element != "boolean" else np.dtype("?")

            def array(v: Any, out: list[bytes], memo: Memo | None) -> None:
                data = np.asarray(v, dtype=dtype).tobytes()
                out.append(struct.pack("<I", len(v)) + data)

            return array

        def messages(v: Any, out: list[bytes], memo: Memo | None) -> None:
            out.append(struct.pack("<I", len(v)))
            for item in v:
                _nested(item, out, memo)

        return messages
    return _nested


def _nested(msg: Any, out: list[bytes], memo: Memo | None) -> None:
    """A message inside another, encoded once per ``memo`` (the world relays each UAV's
    message in every teammate's delivery: one encoding, not one per delivery)."""
    if memo is None:
        _encode(msg, out)
        return
    hit = memo.get(id(msg))
    if hit is None or hit[0] is not msg:  # the message itself is kept, so its id is not reused
        parts: list[bytes] = []
        _encode(msg, parts, memo=memo)
        hit = memo[id(msg)] = (msg, b"".join(parts))
    out.append(hit[1])


def _encode(msg: Any, out: list[bytes], skip: str = "", memo: Memo | None = None) -> None:
    plan = _ENCODERS.get(type(msg))
    if plan is None:
        plan = [(name, _encoder(kind)) for name, kind in msg.get_fields_and_field_types().items()]
        _ENCODERS[type(msg)] = plan
    for name, encode in plan:
        if name != skip:
            encode(getattr(msg, name), out, memo)


def canonical(msg: Any, memo: Memo | None = None) -> bytes:
    """``msg``'s type and every field but its own ``auth_tag``, in one fixed little-endian
    encoding: what the tag covers. ``memo``: nested messages encoded before are reused (they
    must not have changed since)."""
    out = [type(msg).__module__.encode(), b".", type(msg).__name__.encode(), b"\0"]
    _encode(msg, out, skip="auth_tag", memo=memo)
    return b"".join(out)


class KeyFileError(ValueError):
    """A key file that cannot be used (missing, unreadable, readable by others, malformed)."""


def new_key_file(path: Path) -> Path:
    """Write a fresh mission secret to ``path``, readable by its owner only."""
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    with os.fdopen(fd, "w") as fh:
        fh.write(secrets.token_hex(32) + "\n")
    return path


def read_key_file(path: str | Path) -> bytes:
    """The secret in ``path``: 64 hex digits, in a regular file only its owner can read."""
    path = Path(path)
    try:
        info = path.stat()
    except OSError as exc:
        raise KeyFileError(f"key file {path}: {exc.strerror or exc}") from None
    if not stat.S_ISREG(info.st_mode):
        raise KeyFileError(f"key file {path}: not a regular file")
    if info.st_mode & (stat.S_IRWXG | stat.S_IRWXO):
        raise KeyFileError(f"key file {path}: readable by others (mode {stat.S_IMODE(info.st_mode):o}); chmod 600 it")
    try:
        text = path.read_text().strip()
        secret = bytes.fromhex(text)
    except (OSError, UnicodeDecodeError, ValueError):
        raise KeyFileError(f"key file {path}: not 64 hexadecimal digits") from None
    if len(secret) != 32:
        raise KeyFileError(f"key file {path}: {len(secret)} bytes, a mission key has 32")
    return secret


class Keyring:
    """The keys one node uses, derived from the mission secret and its team (the node's
    namespace, ``/`` or ``/NAME``); without a secret every tag is zeros and every message
    passes (a mission run without a key). Two teams given one key file still have keys of
    their own: a message of one team replayed on the other's topics is refused."""

    def __init__(self, secret: bytes | None, team: str = "/") -> None:
        self.secret, self.team = secret, team
        self._keys: dict[str, bytes] = {}
        self._memo: Memo | None = None

    @contextlib.contextmanager
    def nested_once(self) -> Iterator[None]:
        """Within it, a message nested in several signed ones (a report relayed to every
        teammate) is encoded once; the nested messages must not change meanwhile."""
        self._memo = {}
        try:
            yield
        finally:
            self._memo = None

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
        return hmac.new(self.key(role), canonical(msg, self._memo), hashlib.sha256).digest()[:TAG_BYTES]

    def sign(self, msg: Any, role: str) -> Any:
        """``msg`` with its tag for ``role``'s link (zeros without a secret); returns ``msg``."""
        msg.auth_tag = list(self._tag(msg, role)) if self.secret is not None else ZERO_TAG
        return msg

    def verify(self, msg: Any, role: str) -> bool:
        """Whether ``msg`` carries a valid tag for ``role``'s link (always, without a secret)."""
        if self.secret is None:
            return True
        return hmac.compare_digest(bytes(bytearray(msg.auth_tag)), self._tag(msg, role))

    def verify_canonical(self, tag: bytes, encoded: bytes, role: str) -> bool:
        """:meth:`verify` for a message read from its bytes: ``tag`` its auth_tag, ``encoded``
        its :func:`canonical` encoding (``raw_delivery.DeliveryView``)."""
        if self.secret is None:
            return True
        return hmac.compare_digest(tag, hmac.new(self.key(role), encoded, hashlib.sha256).digest()[:TAG_BYTES])


def uav_role(uav_id: int) -> str:
    return f"uav/{uav_id}"


GROUND_ROLE = "ground"
STATUS_ROLE = "status"  # MissionStatus, world -> everyone
PLAN_ROLE = "plan"  # the station's latched ReferencePlan -> UAVs
