"""Writing results safely: into a folder checked before any work, one run at a time, each
file complete or not at all.

- :func:`prepare_out` makes the output folder and proves it writable before a mission or a
  study starts, so a bad ``--out`` (a file, ``/proc``, no permission) fails in a second
  with a message, not after the work with a traceback.
- :func:`out_lock` holds a lock file in the folder: a second run into the same folder is
  refused instead of mixing its files with the first's.
- :func:`write_bytes` / :func:`write_text` write a temporary file beside the target, fsync
  it and rename it over the target: a reader sees the old file or the new one, never half
  of one, and a full disk leaves the old file and no temporary behind.
"""

from __future__ import annotations

import contextlib
import fcntl
import io
import math
import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any, BinaryIO


def strict_json(value: Any) -> Any:
    """``value`` with every non-finite float as ``None``: strict JSON has no ``Infinity`` or
    ``NaN``, and ``null`` is the results' spelling of "unlimited" (a range) or "none" (a
    statistic without data)."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: strict_json(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [strict_json(v) for v in value]
    return value


class OutputError(OSError):
    """An output that cannot be written: a user's problem (the folder, the disk), named."""


def _why(exc: OSError) -> str:
    return exc.strerror or str(exc)


def prepare_out(folder: str | Path) -> Path:
    """The output folder, made if needed and proven writable; :class:`OutputError` if not."""
    path = Path(folder)
    if path.exists() and not path.is_dir():
        raise OutputError(f"--out {path}: is a file, not a folder")
    try:
        path.mkdir(parents=True, exist_ok=True)
        probe = path / f".write-test-{os.getpid()}"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as exc:
        raise OutputError(f"--out {path}: cannot write there ({_why(exc)})") from None
    return path


@contextlib.contextmanager
def out_lock(folder: Path) -> Iterator[None]:
    """Hold ``folder/.lock`` for the block; :class:`OutputError` if another run holds it."""
    try:
        fh = (folder / ".lock").open("a")
    except OSError as exc:
        raise OutputError(f"--out {folder}: cannot lock it ({_why(exc)})") from None
    try:
        try:
            fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise OutputError(f"--out {folder}: another run is writing into it; give this one another --out") from None
        yield
    finally:
        fh.close()


def write_bytes(path: Path, data: bytes) -> Path:
    """``data`` into ``path`` atomically (temporary file, fsync, rename)."""
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        with tmp.open("wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        tmp.replace(path)
    except OSError as exc:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise OutputError(f"{path}: cannot write it ({_why(exc)}); nothing was changed there") from None
    return path


def write_text(path: Path, text: str) -> Path:
    return write_bytes(path, text.encode("utf-8"))


def save_figure(fig: Any, path: Path, **kwargs: Any) -> Path:
    """A matplotlib figure into ``path`` atomically: never a 0-byte or half-written PNG."""
    buffer: BinaryIO = io.BytesIO()
    fig.savefig(buffer, format=path.suffix.lstrip(".") or "png", **kwargs)
    return write_bytes(path, buffer.getvalue())  # type: ignore[attr-defined]
