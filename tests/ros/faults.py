"""What the fault tests check after they killed something: Fast DDS files left in /dev/shm."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

SHM = Path("/dev/shm")


def domain_ports(domain: int) -> range:
    """The RTPS ports of a domain (7400 + 250 d + offsets below 250, the spec's defaults)."""
    base = 7400 + 250 * domain
    return range(base, base + 250)


def domain_port_files(domain: int) -> list[str]:
    """This domain's shared-memory port files (segments, mutexes, locks) in /dev/shm."""
    ports = domain_ports(domain)
    return sorted(
        path.name
        for path in SHM.iterdir()
        if (match := re.search(r"fastrtps_port(\d+)", path.name)) and int(match.group(1)) in ports
    )


def clean_and_list_leftovers(domain: int) -> list[str]:
    """Run both clean-ups (``fastdds shm clean``, then ``uav_coop_ros.shm``) as run_mission.sh
    does, and list this domain's port files still in /dev/shm.

    Only the domain's own files are the test's: pytest workers fly other missions side by
    side, and a process another test killed a moment ago leaves zombies of its own domain,
    which the machine-wide counts of ``fastdds shm clean`` would report here too."""
    subprocess.run(["fastdds", "shm", "clean"], capture_output=True, timeout=60, check=False)
    subprocess.run([sys.executable, "-m", "uav_coop_ros.shm", "--quiet"], timeout=60, check=True)
    return domain_port_files(domain)
