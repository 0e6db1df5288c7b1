"""Deterministic simulation testing (DESIGN.md §7): the protocol objects under any schedule.

Every message between the world, the UAVs and the station takes a seeded random delay (so
topics overtake one another), nodes pause and resume, the world paces its steps, and its
deadline and pace timers run on a virtual clock (:mod:`uav_coop.sim.schedule`). For every
schedule within the lost-deadline the mission equals the lock-step run, compared whole (its
result without the timing keys, and the engine's state: the radio's totals, what it refused,
who is lost, the transit's poses); a node that falls silent from a step on is lost at the
same step whatever the schedule, with the same result.

Each family is a built-in scenario made short, so that hundreds of schedules cost seconds: a
search of ``SEARCH_STEPS``; a transit (and an ingress: the transit with a station, then a
search) whose ingress points and pop-up are moved next to the take-off, so that it flies the
detection, the replan, its uptake, the arrivals and the phase switch in a few steps.
``UAV_COOP_DST_EXAMPLES`` sets the schedules per family (500; ``ros2_ws/test.sh --quick``
runs 50). A failing schedule prints as the ``Chaos(...)``
that replays it: ``fly(mission, team, chaos=..., timing=...)``.
"""

from __future__ import annotations

import functools
import os
from dataclasses import replace
from typing import Any

import pytest
from hypothesis import HealthCheck, given, note, settings
from hypothesis import strategies as st

from uav_coop.model import Scenario
from uav_coop.scenario import load_scenario
from uav_coop.sim.mission import Mission
from uav_coop.sim.nodes.world import WorldTiming
from uav_coop.sim.results import comparable
from uav_coop.sim.runner import LocalTeam, fly
from uav_coop.sim.schedule import Chaos, Outage, Pause

EXAMPLES = int(os.environ.get("UAV_COOP_DST_EXAMPLES", "500"))
SEARCH_STEPS = 6
#: The world's deadline (virtual seconds); a schedule's delays and pauses stay inside it.
DEADLINE_S = 2.0
#: Each message's delay at most, and a pause's longest: a phase of a step carries two
#: messages one way and may meet one pause (2 × 0.45 + 0.9 < 2.0).
MAX_DELAY_S = 0.45
MAX_PAUSE_S = 0.9
PACES = (0.0, 0.05, 0.3, 1.0, 2.5)


def short_search(name: str, k_max: int = SEARCH_STEPS) -> Scenario:
    s = load_scenario(name)
    return replace(s, public=replace(s.public, k_max=k_max))


def short_transit(name: str) -> Scenario:
    """``name``'s transit made short: each ingress point seven cells east of its UAV's
    take-off, the pop-up appearing at step 2 between the first two UAVs' paths (detected,
    replanned around, taken), then a short search."""
    s = short_search(name, 4)
    assert s.transit is not None
    vehicles = s.public.vehicles
    goals = tuple((v.start[0] + 7, v.start[1]) for v in vehicles)
    centre = (vehicles[0].start[0] + 4.0, (vehicles[0].start[1] + vehicles[1].start[1]) / 2)
    popup = replace(s.transit.popup, centre=centre, step=2)
    return replace(s, transit=replace(s.transit, goals=goals, popup=popup))


#: family -> (scenario, steps to fly (None: to the end), outages every schedule has)
FAMILIES: dict[str, tuple[Any, int | None, tuple[Outage, ...]]] = {
    "default": (lambda: short_search("default"), None, ()),
    "lossy": (lambda: short_search("lossy"), None, ()),
    "relay": (lambda: short_search("relay"), None, ()),
    "transit": (lambda: short_transit("transit"), None, ()),  # no station: the replan is broadcast
    "ingress": (lambda: short_transit("ingress"), None, ()),  # the station replans, over lossy links
    "a-uav-lost": (lambda: short_search("lossy", 10), None, (Outage("uav1", "search", 3),)),
    "the-station-lost": (lambda: short_search("relay", 10), None, (Outage("ground", "search", 4),)),
}


def state(mission: Mission[Any]) -> dict[str, Any]:
    """The mission as far as it went, whole: its result (partial if it is not over) without
    the timing keys, and what the engine holds besides."""
    result = mission.result() if mission.done else mission.partial_result("flown this far")
    tw = mission.transit_world
    return {
        "result": comparable(result.to_dict()),
        "phase": mission.phase,
        "step": mission.step,
        "totals": mission.totals(),
        "refused": sorted(mission.refused.items()),
        "lost": sorted(mission.lost),
        "station_lost": mission.station_lost,
        "adopted": list(mission.adopted),
        "poses": None if tw is None else [(p.x, p.y, p.theta) for p in tw.poses],
        "arrived": None if tw is None else list(tw.arrived),
    }


def flown(family: str, chaos: Chaos | None, pace_s: float = 0.0) -> dict[str, Any]:
    make, steps, _ = FAMILIES[family]
    mission: Mission[Any] = Mission(make(), with_bounds=False)
    timing = WorldTiming(step_deadline_s=DEADLINE_S, startup_timeout_s=1.0, pace_s=pace_s)
    fly(mission, LocalTeam(mission), max_steps=steps, chaos=chaos, timing=timing)
    return state(mission)


@functools.cache
def lockstep(family: str) -> dict[str, Any]:
    """The family's mission in the lock-step (every message at once), with its outages."""
    return flown(family, Chaos(outages=FAMILIES[family][2]))


def nodes_of(family: str) -> list[str]:
    scenario = FAMILIES[family][0]()
    return [f"uav{i}" for i in range(len(scenario.public.vehicles))] + (["ground"] if scenario.ground else [])


@st.composite
def schedules(draw: st.DrawFn, family: str) -> tuple[Chaos, float]:
    """A schedule within the lost-deadline: delays, at most one pause per node, a pace."""
    pauses = []
    for node in nodes_of(family):
        if draw(st.booleans()):
            start = draw(st.floats(0.0, 40.0, allow_nan=False))
            pauses.append(Pause(node, start, draw(st.floats(0.0, MAX_PAUSE_S, allow_nan=False))))
    chaos = Chaos(
        seed=draw(st.integers(0, 2**32 - 1)),
        max_delay_s=draw(st.floats(0.0, MAX_DELAY_S, allow_nan=False)),
        pauses=tuple(pauses),
        outages=FAMILIES[family][2],
    )
    return chaos, draw(st.sampled_from(PACES))


@pytest.mark.slow
@pytest.mark.parametrize("family", list(FAMILIES))
def test_every_schedule_within_the_deadline_flies_the_lockstep_mission(family):
    expected = lockstep(family)

    @settings(max_examples=EXAMPLES, deadline=None, suppress_health_check=[HealthCheck.too_slow])
    @given(schedules(family))
    def check(schedule: tuple[Chaos, float]) -> None:
        chaos, pace = schedule
        note(f"replay: fly(mission, team, chaos={chaos!r}, timing=WorldTiming(pace_s={pace}))")
        assert flown(family, chaos, pace) == expected

    check()


def test_the_lost_families_lose_their_node_at_the_documented_step():
    """A UAV silent from search step 3 misses steps 3, 4 and 5 (max_missed 3) and is lost
    there; the station silent from step 4 likewise (its report for step 5 is its first
    missing one)."""
    uav = lockstep("a-uav-lost")
    assert uav["lost"] == [1] and uav["result"]["messages"]["lost_uavs"] == [1]
    flight = uav["result"]["vehicles"][1]["trajectory"]
    assert flight[4] != flight[5] == flight[-1] and set(map(tuple, flight[5:])) == {tuple(flight[5])}
    station = lockstep("the-station-lost")
    assert station["station_lost"] and station["result"]["messages"]["ground"]["lost"]
    assert lockstep("relay")["result"] != flown("relay", Chaos(outages=(Outage("ground", "search", 4),)))["result"]


def test_a_pause_past_the_deadline_changes_the_mission():
    """The property is not empty: a UAV that pauses longer than a deadline misses a step."""
    late = flown("default", Chaos(pauses=(Pause("uav2", 0.0, DEADLINE_S * 1.5),)))
    assert late != lockstep("default")
    assert late["refused"]  # its late messages were refused and counted


def test_a_paced_world_takes_the_station_report_that_comes_between_steps():
    """The pace bug: a paced world waits between steps, and the station's report for the
    next step often comes then; it is on time (before, the station was marked lost)."""
    chaos = Chaos(seed=1, max_delay_s=0.3)
    paced = flown("relay", chaos, pace_s=2.5)
    assert not paced["station_lost"] and paced["refused"] == []
    assert paced == lockstep("relay")


@pytest.mark.parametrize("family", ["transit", "ingress"])
def test_the_transit_families_fly_the_replan_its_uptake_and_the_switch_to_the_search(family):
    done = lockstep(family)
    transit = done["result"]["transit"]
    assert transit["popup"]["detected_step"] is not None and None not in transit["popup"]["adopted_step"]
    assert transit["arrived"] == [True] * 4 and transit["popup"]["avoided"]
    assert done["phase"] == "search" and done["result"]["steps"] > 0


class Listening(LocalTeam):
    """The in-process team, keeping what the world says (its node logs it)."""

    said: list[tuple[str, str]]

    def world_effects(self, out: Any) -> None:
        self.said.extend(out.log)
        super().world_effects(out)


def test_a_lost_node_is_said_aloud_with_why():
    """The world's log names each lost node with why, once; its summary line names the lost
    UAVs and the station; the diagnostics say why (uav_coop.sim.wire.diagnostics)."""
    from uav_coop.sim import wire
    from uav_coop.sim.nodes.world import WorldProtocol
    from uav_coop.sim.schedule import Scheduler

    mission: Mission[Any] = Mission(short_search("relay", 10), with_bounds=False)
    team = Listening(mission)
    team.said = []
    world = WorldProtocol(mission, WorldTiming(step_deadline_s=DEADLINE_S), 0.0, step_by_step=True)
    world.connect(0.0, [0, 1, 3], True)  # UAV 2 never joins: the start-up deadline passes
    Scheduler(world, team, Chaos(outages=(Outage("ground", "search", 4),))).run(world.tick(61.0))
    warnings = [text for level, text in team.said if level == "warning"]
    assert warnings == [
        "UAV 2 did not connect within 60 s: lost",
        "the ground station missed 3 deadlines in a row at search step 7: lost",
    ]
    summary = team.said[-1][1]
    assert summary.startswith("mission over at step 10") and "lost UAVs [2], ground station lost (UAV 2: did" in summary
    status = {s["name"]: s for s in wire.diagnostics(mission, "world_sim", wire.stamp(0, 1.0))["status"]}
    assert status["world_sim: uav2"]["message"] == "lost: did not connect within 60 s"
    assert status["world_sim: ground"]["message"].startswith("lost: missed 3 deadlines in a row")
