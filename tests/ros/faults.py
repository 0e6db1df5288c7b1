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


def clean_and_list_leftovers(domain: int) -> list[str]:
    """Run both clean-ups (``fastdds shm clean``, then ``uav_coop_ros.shm``) as run_mission.sh
    does, and list this domain's port files still in /dev/shm, and any zombie either found
    on a second pass."""
    subprocess.run(["fastdds", "shm", "clean"], capture_output=True, timeout=60, check=False)
    subprocess.run([sys.executable, "-m", "uav_coop_ros.shm", "--quiet"], timeout=60, check=True)
    again = subprocess.run(["fastdds", "shm", "clean"], capture_output=True, text=True, timeout=60).stdout
    left = [] if "0 zombie ports cleaned" in again and "0 zombie segments cleaned" in again else [again]
    ports = domain_ports(domain)
    for path in SHM.iterdir():
        match = re.search(r"fastrtps_port(\d+)", path.name)
        if match and int(match.group(1)) in ports:
            left.append(path.name)
    return sorted(left)
