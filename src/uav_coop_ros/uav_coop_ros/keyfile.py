"""The mission's secret on disk (:mod:`uav_coop_ros.auth` derives the keys from it).

Standard library only: ``run_mission.sh`` makes a key with ``python -m uav_coop_ros.keyfile
PATH`` before any node starts, and that should not cost the imports of rclpy and NumPy.
"""

from __future__ import annotations

import os
import secrets
import stat
import sys
from pathlib import Path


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


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit("usage: python -m uav_coop_ros.keyfile PATH  (writes a fresh mission key, mode 600)")
    new_key_file(Path(sys.argv[1]))
