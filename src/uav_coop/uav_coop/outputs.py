"""Writing results safely: into a folder checked before any work, one run at a time, each
file complete or not at all.

- :func:`prepare_out` makes the output folder and proves it writable before a mission or a
  study starts, so a bad ``--out`` (a file, ``/proc``, no permission) fails in a second
  with a message, not after the work with a traceback.
- :func:`out_lock` locks the folder itself (``flock`` on the folder, as ``run_mission.sh``
  does): a second run into the same folder is refused instead of mixing its files with the
  first's. No lock file: nothing to plant a link at.
- :func:`write_bytes` / :func:`write_text` write a temporary file beside the target, fsync
  it and rename it over the target: a reader sees the old file or the new one, never half
  of one, and a full disk leaves the old file and no temporary behind.

No file is written through a link someone planted in the folder: probes and temporaries
are created new (``mkstemp``: ``O_CREAT | O_EXCL``, a random name), and the rename replaces
whatever has the final name, a link included, without following it.
"""

from __future__ import annotations

import contextlib
import fcntl
import io
import math
import os
import tempfile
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


def _umask() -> int:
    current = os.umask(0)
    os.umask(current)
    return current


#: What a new output file's mode is (as ``open`` would make it under the process's umask).
FILE_MODE = 0o666 & ~_umask()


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
        fd, probe = tempfile.mkstemp(prefix=".write-test-", dir=path)  # new, never a planted link
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise OutputError(f"--out {path}: cannot write there ({_why(exc)})") from None
    return path


@contextlib.contextmanager
def out_lock(folder: Path) -> Iterator[None]:
    """Hold a lock on ``folder`` itself for the block (the one ``run_mission.sh`` takes);
    :class:`OutputError` if another run holds it."""
    try:
        fd = os.open(folder, os.O_RDONLY | os.O_DIRECTORY)
    except OSError as exc:
        raise OutputError(f"--out {folder}: cannot lock it ({_why(exc)})") from None
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise OutputError(f"--out {folder}: another run is writing into it; give this one another --out") from None
        yield
    finally:
        os.close(fd)


def write_bytes(path: Path, data: bytes) -> Path:
    """``data`` into ``path`` atomically (temporary file, fsync, rename)."""
    tmp: str | None = None
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, FILE_MODE)  # mkstemp makes it owner-only; as open() would under the umask
        os.replace(tmp, path)  # replaces the name, a planted link too, without following it
    except OSError as exc:
        if tmp is not None:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
        raise OutputError(f"{path}: cannot write it ({_why(exc)}); nothing was changed there") from None
    return path


def write_text(path: Path, text: str) -> Path:
    return write_bytes(path, text.encode("utf-8"))


def save_figure(fig: Any, path: Path, **kwargs: Any) -> Path:
    """A matplotlib figure into ``path`` atomically: never a 0-byte or half-written PNG."""
    buffer: BinaryIO = io.BytesIO()
    fig.savefig(buffer, format=path.suffix.lstrip(".") or "png", **kwargs)
    return write_bytes(path, buffer.getvalue())  # type: ignore[attr-defined]
