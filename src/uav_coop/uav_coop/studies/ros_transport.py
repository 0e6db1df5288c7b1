"""Monte Carlo missions flown by the ROS system (``uavcoop montecarlo --transport ros``).

Each mission of a study is a real multi-process ROS 2 mission: the configuration's scenario
is written to a file with the planner (and its options) in it, and the workspace's own
``run_mission.sh`` flies it (the world, a process per UAV, on a ROS domain it claims for
itself, loopback discovery), exactly as a user starts the main job. Its ``results.json``
gives the row; the bounds are computed here, as in process. The core imports no ROS: it
only starts the workspace's script, found through ``UAV_COOP_WS`` (``ros2_ws/env.sh`` and
``ros2_ws/uavcoop.sh`` set it).

One mission, two transports: for the same seed the rows equal the in-process study's but
for ``TIMING_COLUMNS`` (``tests/ros/test_montecarlo_ros.py``).
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import tempfile
from dataclasses import replace
from pathlib import Path
from typing import Any

import yaml

from uav_coop.model import Scenario
from uav_coop.outputs import write_text
from uav_coop.scenario import scenario_to_dict
from uav_coop.sim.results import mission_bounds
from uav_coop.studies.montecarlo import MonteCarloConfig, mission_row, task_scenario
from uav_coop.studies.sweep import SweepError

#: Wall seconds one ROS mission may take before the study stops with an error.
MISSION_TIMEOUT_S = 600.0


def find_run_mission() -> Path:
    """``$UAV_COOP_WS/run_mission.sh``; :class:`SweepError` saying how to get one."""
    ws = os.environ.get("UAV_COOP_WS")
    if not ws:
        raise SweepError(
            "--transport ros flies each mission with ros2_ws/run_mission.sh: run it with ros2_ws/uavcoop.sh, "
            "or after `source ros2_ws/env.sh` (they set UAV_COOP_WS)"
        )
    script = Path(ws) / "run_mission.sh"
    if not script.is_file():
        raise SweepError(f"--transport ros: UAV_COOP_WS={ws} holds no run_mission.sh")
    return script


def fly_ros(scenario: Scenario, script: Path, folder: Path, timeout: float = MISSION_TIMEOUT_S) -> dict[str, Any]:
    """One mission through ``script`` (run_mission.sh); its ``results.json``."""
    path = folder / "scenario.yaml"
    write_text(path, yaml.safe_dump(scenario_to_dict(scenario), sort_keys=False))
    out = folder / "out"
    try:
        proc = subprocess.run(
            [str(script), "--scenario", str(path), "--out", str(out), "--timeout", str(timeout)],
            capture_output=True,
            text=True,
            timeout=timeout + 120,
        )
    except subprocess.TimeoutExpired:
        raise SweepError(f"mission {scenario.name}: run_mission.sh did not end within {timeout + 120:.0f} s") from None
    if proc.returncode != 0:
        tail = proc.stderr.strip().splitlines()[-5:]
        raise SweepError(f"mission {scenario.name}: run_mission.sh exited {proc.returncode}: " + " / ".join(tail))
    doc: dict[str, Any] = json.loads((out / "results.json").read_text())
    return doc


def run_task_ros(
    base: Scenario, config: MonteCarloConfig, script: str, index: int, level: float
) -> list[dict[str, Any]]:
    """:func:`uav_coop.studies.montecarlo.run_task` with every mission flown by the ROS system."""
    scenario, distributions = task_scenario(base, config, index, level)
    bound_values = mission_bounds(scenario, distributions)
    rows = []
    for planner in config.planners:
        flown = replace(scenario, planner=planner, planner_options=dict(config.planner_options.get(planner, {})))
        with tempfile.TemporaryDirectory(prefix="uavcoop-mc-") as tmp:
            doc = fly_ros(flown, Path(script), Path(tmp))
        # The nodes time their planning in their own logs, not in results.json: no figure here.
        rows.append(mission_row(index, level, planner, doc, bound_values, math.nan))
    return rows
