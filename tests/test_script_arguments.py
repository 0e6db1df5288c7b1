"""The node scripts refuse bad arguments before any node starts: exit 2 and one line that
names the script, the option and the value."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest

pytestmark = pytest.mark.processes  # every test here starts processes (tests/conftest.py: tiers)

WS = Path(__file__).resolve().parents[1] / "ros2_ws"

CASES = [
    ("run_mission.sh", ["--seed", "1x"], "--seed must be a non-negative integer, got '1x'"),
    ("run_mission.sh", ["--seed", "-3"], "--seed must be a non-negative integer"),
    ("run_mission.sh", ["--seed"], "--seed needs a value"),
    ("run_mission.sh", ["--deadline", "0"], "--deadline must be more than 0"),
    ("run_mission.sh", ["--deadline", "abc"], "--deadline must be a number of seconds, got 'abc'"),
    ("run_mission.sh", ["--pace", "-1"], "--pace must be a number of seconds"),
    ("run_mission.sh", ["--chaos", "soon"], "--chaos must be a number of milliseconds from 0 to 10000, got 'soon'"),
    ("run_mission.sh", ["--chaos", "20000"], "--chaos must be a number of milliseconds from 0 to 10000"),
    ("run_mission.sh", ["--chaos-seed", "-3"], "--chaos-seed"),
    ("run_mission.sh", ["--seed", str(2**40)], "--seed must be at most 2147483647"),
    ("run_mission.sh", ["--out", "/dev/null"], "--out /dev/null: is a file, not a folder"),
    ("start_world.sh", ["--seed", "2147483648"], "--seed must be at most 2147483647"),
    ("run_mission.sh", ["--timeout", "-5"], "--timeout must be a number of seconds"),
    ("run_mission.sh", ["--teammates", "psychic"], "--teammates must be one of: naive olfo"),
    ("run_mission.sh", ["--out", "--seed", "1"], "--out needs a value"),
    ("start_world.sh", ["--max-missed", "0"], "--max-missed must be at least 1"),
    ("start_world.sh", ["--deadline", "1e3"], "--deadline must be a number of seconds"),
    ("start_world.sh", ["--seed", "1.5"], "--seed must be a non-negative integer"),
    ("start_uav.sh", ["x"], "ID must be a UAV index"),
    ("start_uav.sh", ["0", "--seed", "1x"], "--seed must be a non-negative integer, got '1x'"),
    ("start_uav.sh", ["0", "--publish-every", "0"], "--publish-every must be at least 1"),
    ("start_uav.sh", ["0", "--option", "fixed"], "--option expects KEY=VALUE, got 'fixed'"),
    ("start_uav.sh", ["0", "--teammates", "z"], "--teammates must be one of: naive olfo"),
    ("start_uav.sh", ["0", "--planner"], "--planner needs a value"),
    ("start_uav.sh", ["9"], "ID 9 is not a UAV of scenario default (it has 4: 0..3)"),
    ("start_uav.sh", ["0", "--scenario", "no/such.yaml"], "no/such.yaml"),
    ("start_uav.sh", ["0", "--bogus"], "start_uav.sh: unknown option '--bogus'"),
    ("start_uavs.sh", ["0-x"], "start_uavs.sh: IDS must look like 0, 0-7 or 0,2,5, got '0-x'"),
    ("start_uavs.sh", ["3-1"], "the range '3-1' runs backwards"),
    ("start_uavs.sh", ["0-99999999999"], "ID 99999999999 is not a UAV index of any scenario"),
    ("start_uavs.sh", ["0,2-5"], "ID 4 is not a UAV of scenario default (it has 4: 0..3)"),
    ("start_uavs.sh", ["0-3", "--teammates", "z"], "--teammates must be one of: naive olfo"),
    ("run_mission.sh", ["--uavs-per-process", "0"], "--uavs-per-process must be auto or a number of UAVs"),
    ("run_mission.sh", ["--uavs-per-process", "most"], "--uavs-per-process must be auto or a number of UAVs"),
    ("run_mission.sh", ["--startup-timeout", "soon"], "--startup-timeout must be a number of seconds"),
    ("start_world.sh", ["--startup-timeout", "-1"], "--startup-timeout must be a number of seconds"),
]


@pytest.mark.parametrize(("script", "args", "message"), CASES, ids=[f"{c[0]} {' '.join(c[1])}" for c in CASES])
def test_bad_arguments_exit_2_naming_the_problem(script, args, message):
    proc = subprocess.run(["bash", str(WS / script), *args], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2, proc.stderr
    assert message in proc.stderr
    assert "Traceback" not in proc.stderr and "unbound variable" not in proc.stderr
    assert "starting" not in proc.stdout.lower()


def test_the_default_layout_counts_cores_not_openmp_threads():
    """`--uavs-per-process auto` spreads the UAVs over the cores; OMP_NUM_THREADS (which
    `nproc` also reads, and which Dask sets for its workers) caps threads, not processes."""

    def auto(**env: str) -> str:
        command = f"source {WS / 'tools' / 'args.sh'}; auto_uavs_per_process 8"
        proc = subprocess.run(["bash", "-c", command], capture_output=True, text=True, env={**os.environ, **env})
        assert proc.returncode == 0, proc.stderr
        return proc.stdout.strip()

    cores = len(os.sched_getaffinity(0))
    assert auto() == str(-(-8 // min(8, cores)))
    assert auto(OMP_NUM_THREADS="1", OMP_THREAD_LIMIT="1") == auto()
