"""What a killed process leaves in Fast DDS's shared memory, and removing it.

Fast DDS's shared-memory transport keeps, per port, a segment ``fastrtps_portN``, its mutex
``sem.fastrtps_portN_mutex`` and, while the port's owner lives, a lock file
``fastrtps_portN_el``. ``fastdds shm clean`` removes the segments and ports whose lock is
no longer held. It misses one case: a port whose owner exited cleanly while a peer that had
it open was killed. The owner removes its lock but not the segment (the dead peer's
reference is never given back), and with no lock left the tool does not see it. Those
files are removed here, and only when nothing can still use them: no lock file, and no live
process mapping them or holding them open (a port being created is open in its creator
before its lock exists). ``min_age_s`` can spare recent files too.

Run after ``fastdds shm clean``: ``python -m uav_coop_ros.shm [--dir /dev/shm]``.
"""

from __future__ import annotations

import argparse
import os
import re
import sys
import time
from pathlib import Path

PORT = re.compile(r"fastrtps_port(\d+)")


def mapped_paths(proc: Path = Path("/proc")) -> set[str]:
    """Every file some process on this machine (that we may look at) has mapped or open."""
    seen: set[str] = set()
    for pid_dir in proc.iterdir():
        if not pid_dir.name.isdigit():
            continue
        try:
            for line in (pid_dir / "maps").read_text().splitlines():
                parts = line.split(maxsplit=5)
                if len(parts) == 6:
                    seen.add(parts[5].removesuffix(" (deleted)"))
            for fd in (pid_dir / "fd").iterdir():
                seen.add(os.readlink(fd))
        except OSError:  # gone meanwhile, or not ours to read: it maps nothing we may remove
            continue
    return seen


def orphan_ports(shm: Path = Path("/dev/shm"), min_age_s: float = 0.0, in_use: set[str] | None = None) -> list[Path]:
    """The files of Fast DDS ports that nothing can use any more (see the module's doc)."""
    used = mapped_paths() if in_use is None else in_use
    now = time.time()
    orphans: list[Path] = []
    for segment in sorted(shm.glob("fastrtps_port*")):
        match = PORT.fullmatch(segment.name)
        if match is None:
            continue  # a lock file (_el) or a name that is not a port
        files = [segment, shm / f"sem.fastrtps_port{match.group(1)}_mutex"]
        if (shm / f"{segment.name}_el").exists():
            continue  # its owner's lock: fastdds shm clean's business
        try:
            young = now - segment.stat().st_mtime < min_age_s
        except FileNotFoundError:
            continue
        if young or any(str(f) in used for f in files):
            continue
        orphans.extend(f for f in files if f.exists())
    return orphans


def remove_orphan_ports(shm: Path = Path("/dev/shm"), min_age_s: float = 0.0) -> list[Path]:
    """Remove :func:`orphan_ports`; returns what was removed."""
    removed = []
    for path in orphan_ports(shm, min_age_s):
        try:
            path.unlink()
            removed.append(path)
        except FileNotFoundError:
            continue
        except PermissionError:  # another user's: not ours to clean
            continue
    return removed


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m uav_coop_ros.shm",
        description="Remove the Fast DDS shared-memory ports that `fastdds shm clean` misses: "
        "a port with no owner's lock that no live process maps or holds open.",
    )
    parser.add_argument("--dir", default="/dev/shm", help="the shared-memory folder (default: /dev/shm)")
    parser.add_argument("--min-age", type=float, default=0.0, help="seconds a port must be untouched (default: 0)")
    parser.add_argument("-q", "--quiet", action="store_true", help="print nothing")
    args = parser.parse_args(argv)
    if not args.min_age >= 0:
        parser.error(f"--min-age: must be at least 0, got {args.min_age}")
    shm = Path(args.dir)
    if not shm.is_dir():
        parser.error(f"--dir: {shm} is not a folder")
    removed = remove_orphan_ports(shm, args.min_age)
    if not args.quiet:
        print(f"{len(removed)} orphan Fast DDS port files removed from {shm}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
