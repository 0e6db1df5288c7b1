"""The world node's parameters."""

from __future__ import annotations

from uav_coop_ros.chaos import CHAOS_PARAMETERS
from uav_coop_ros.node_tools import Param

PARAMETERS = (
    Param("scenario", "default", "scenario file (YAML) or built-in name"),
    Param("seed", -1, "seed of the channel models and the truth's draws; -1: the scenario's", -1, 2**31 - 1),
    Param("planner", "", "the UAVs' planner, recorded in results.json; empty: the scenario's"),
    Param("teammates", "", "the UAVs' teammate policy (naive, olfo), recorded in results.json; empty: the scenario's"),
    Param("out_dir", "", "folder for results.json at the end; empty: write nothing"),
    Param("step_deadline_s", 2.0, "wall seconds to wait for each phase of a step for late UAVs", 0.01, 3600.0),
    Param("max_missed", 3, "deadlines a UAV (or the station) may miss in a row before it is lost", 1, 1000),
    Param(
        "startup_timeout_s", 60.0, "wall seconds to wait for every UAV to connect before the first step", 0.1, 3600.0
    ),
    Param("step_period_s", 1.0, "simulated seconds per step (/clock)", 1e-6, 3600.0),
    Param(
        "stats_every", 10, "publish per-link stats and ground-truth markers every N steps (and at the end)", 1, 10**5
    ),
    Param("pace_s", 0.0, "least wall seconds per step, to watch a mission live; 0: as fast as it goes", 0.0, 3600.0),
    Param("key_file", "", "the mission's key file (64 hex digits, readable by its owner only); empty: no tags"),
    Param("recorded", False, "the mission is recorded: start only once the recorder hears every writer too"),
    Param("stay_up", False, "keep the node (and its latched topics) up after the mission ends"),
    *CHAOS_PARAMETERS,
)
