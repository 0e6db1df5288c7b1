"""Static checks of the core: mypy (strict), ruff, and no ROS import."""

import pathlib
import re
import subprocess
import sys

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]
CORE = REPO / "src" / "uav_coop" / "uav_coop"
LINTED = ["src", "tests", "ros2_ws/tools"]


@pytest.mark.processes
def test_mypy_strict_on_the_core():
    proc = subprocess.run([sys.executable, "-m", "mypy", str(CORE)], capture_output=True, text=True, cwd=REPO)
    assert proc.returncode == 0, proc.stdout + proc.stderr


@pytest.mark.processes
def test_ruff_lint_and_format():
    lint = subprocess.run([sys.executable, "-m", "ruff", "check", *LINTED], capture_output=True, text=True, cwd=REPO)
    assert lint.returncode == 0, lint.stdout
    fmt = subprocess.run(
        [sys.executable, "-m", "ruff", "format", "--check", *LINTED], capture_output=True, text=True, cwd=REPO
    )
    assert fmt.returncode == 0, fmt.stdout


def test_the_core_never_imports_ros():
    pattern = re.compile(r"^\s*(import|from)\s+(rclpy|rosidl|uav_coop_msgs|std_msgs|nav_msgs|geometry_msgs)\b", re.M)
    offenders = [str(p) for p in CORE.rglob("*.py") if pattern.search(p.read_text())]
    assert offenders == []
