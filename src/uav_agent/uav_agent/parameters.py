"""The UAV node's parameters, and the protocol they set up (pure: no rclpy node).

:func:`uav_setup` turns the declared values into the core's configuration, checking each
one and naming the parameter that is wrong (``ValueError``).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, replace
from typing import Any

from uav_coop.estimation.teammates import POLICIES, TeammateModel
from uav_coop.model import Scenario
from uav_coop.search.kinematics import Cell
from uav_coop.search.planners import available_planners
from uav_coop.sim.agent import Agent
from uav_coop.sim.mission import search_scenario
from uav_coop.sim.nodes.uav import UavProtocol
from uav_coop.sim.transit.agent import TransitAgent
from uav_coop.sim.transit.planning import transit_foraging, transit_smoothing
from uav_coop_ros.chaos import CHAOS_PARAMETERS
from uav_coop_ros.node_tools import WORLD_GRACE, Param

#: A UAV node younger than this (wall seconds) that hears another node with the mission key
#: command its UAV leaves (the default of parameter twin_grace_s).
TWIN_GRACE_S = 5.0


PARAMETERS = (
    Param("uav_id", 0, "this UAV's index in the scenario's vehicle list", 0, 65535),
    Param("scenario", "default", "scenario file (YAML) or built-in name; the UAV reads only its public part"),
    Param("planner", "", f"planner ({', '.join(available_planners())}); empty: the scenario's planner"),
    Param("planner_options", "{}", 'planner options as a JSON object, e.g. {"assignment": "fixed"}'),
    Param("step_period_s", 1.0, "simulated seconds per step (message stamps)", 1e-6, 3600.0),
    Param("publish_every", 10, "publish the belief map and plan every N steps (0: never)", 0, 100000),
    Param(
        "teammates",
        "",
        "teammates between updates: naive (last received state) or olfo (predicted); empty: the scenario's",
    ),
    Param("key_file", "", "the mission's key file (64 hex digits, owner-only); empty: messages carry no tags"),
    Param("recorded", False, "the mission is recorded: join only once the recorder hears every writer too"),
    Param(
        "twin_grace_s",
        TWIN_GRACE_S,
        "wall seconds after its start in which this node leaves if another node with the key flies its UAV",
        0.0,
        3600.0,
    ),
    WORLD_GRACE,
    Param(
        "markov_order",
        -1,
        "order of the update-time Markov chain; -1: the scenario's (null there: chosen by BIC)",
        -1,
        8,
    ),
    Param(
        "seed",
        -1,
        "seed of the UAV's own random draws (the foraging model's sensing errors); -1: the scenario's, as the "
        "world's seed parameter",
        -1,
        2**31 - 1,
    ),
    *CHAOS_PARAMETERS,
)


@dataclass(frozen=True)
class UavSetup:
    """What the parameters make of the scenario for one UAV."""

    planner: str
    options: dict[str, Any]
    teammates: TeammateModel
    seed: int


def uav_setup(values: dict[str, Any], scenario: Scenario) -> UavSetup:
    """The UAV's planner, its options, its teammate model and its seed, from the parameters'
    ``values`` (empty or -1: the scenario's)."""
    try:
        options = json.loads(values["planner_options"])
    except json.JSONDecodeError as exc:
        raise ValueError(f"parameter planner_options: not JSON ({exc})") from None
    if not isinstance(options, dict):
        raise ValueError("parameter planner_options: must be a JSON object")
    teammates = scenario.teammates
    policy = values["teammates"]
    if policy:
        if policy not in POLICIES:
            raise ValueError(f"parameter teammates: must be one of {', '.join(POLICIES)}, got {policy!r}")
        teammates = replace(teammates, policy=policy)
    order = int(values["markov_order"])
    if order >= 0:
        teammates = replace(teammates, order=order, max_order=max(order, teammates.max_order, 1))
    seed = int(values["seed"])
    return UavSetup(values["planner"] or scenario.planner, options, teammates, scenario.seed if seed < 0 else seed)


def uav_protocol(uav_id: int, scenario: Scenario, setup: UavSetup) -> UavProtocol:
    """UAV ``uav_id``'s protocol: its search agent (built now, so that a bad planner option
    fails at start-up) and, for an ingress, how it builds its transit agent once it has its
    reference path. An ingress mission searches from the ingress points
    (:func:`uav_coop.sim.mission.search_scenario`)."""
    ground_cell = None if scenario.ground is None else scenario.ground.cell
    search = scenario if scenario.transit is None else search_scenario(scenario)
    agent = Agent(
        search.public, uav_id, setup.planner, setup.options, setup.teammates, scenario.resend_window, ground_cell
    )
    spec = scenario.transit
    if spec is None:
        return UavProtocol(uav_id, agent)

    def transit_agent(path: tuple[Cell, ...]) -> TransitAgent:
        foraging, smoothing = transit_foraging(spec), transit_smoothing(spec)
        return TransitAgent(uav_id, scenario, path, foraging, setup.teammates.policy, None, setup.seed, smoothing)

    return UavProtocol(uav_id, agent, transit=transit_agent)


def parse_uav_ids(text: str) -> list[int]:
    """``0-7``, ``0,2,5`` or ``0-3,8``: UAV indices, ascending, each once. Raises
    ``ValueError`` naming what is wrong."""
    ids: set[int] = set()
    for part in (p.strip() for p in text.split(",")):
        low, dash, high = part.partition("-")
        if not low.isdigit() or (dash and not high.isdigit()):
            raise ValueError(f"UAV ids must look like 0, 0-7 or 0,2,5; got {text!r}")
        first, last = int(low), int(high) if dash else int(low)
        if last < first:
            raise ValueError(f"UAV ids: the range {part!r} runs backwards")
        if last >= 100_000:
            raise ValueError(f"UAV ids: {last} is not a UAV index of any scenario")
        ids.update(range(first, last + 1))
    return sorted(ids)
