"""The ``guarded`` planner's guarantee: every target exhaustive search (ES) finds by k_max, it
finds by k_max, on any grid, team, targets, starts and links, each UAV on its own view."""

from __future__ import annotations

from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from uav_coop.model import Scenario
from uav_coop.scenario import load_scenario, parse_scenario
from uav_coop.search.guard import GuardedPlanner
from uav_coop.search.planners import PlannerOptionError, TeamView, create_planner, es_horizon, planner_options
from uav_coop.sim.runner import run_mission

LOSSY = {
    "range": 4.0,
    "gilbert_elliott": {"p_good_to_bad": 0.3, "p_bad_to_good": 0.3, "loss_good": 0.0, "loss_bad": 1.0},
}


@st.composite
def missions(draw: Any) -> Scenario:
    """A random mission: grid 4–14 a side, 1–4 UAVs spread or side by side, 1–3 targets
    anywhere (the prior may be right or wrong), k_max around ES's horizon, perfect or lossy links."""
    w, h = draw(st.integers(4, 14)), draw(st.integers(4, 14))
    m, n = draw(st.integers(1, 4)), draw(st.integers(1, 3))
    cells = draw(
        st.lists(st.tuples(st.integers(0, w - 1), st.integers(0, h - 1)), min_size=n + m, max_size=n + m, unique=True)
    )
    targets, starts = cells[:n], cells[n:]
    if draw(st.booleans()):  # side by side from the first start
        x0, y0 = starts[0]
        near = [(x, y) for x in range(x0, w) for y in range(y0, h) if (x, y) not in targets]
        starts = near[:m] if len(near) >= m else starts
    es = es_horizon(w, h, m)
    k_max = max(1, es + draw(st.integers(-es // 4, es // 2)))
    doc: dict[str, Any] = {
        "name": "guard-property",
        "grid": {"width": w, "height": h},
        "k_max": k_max,
        "seed": draw(st.integers(0, 10_000)),
        "vehicles": [{"start": [x + 1, y + 1], "heading": 45 * draw(st.integers(0, 7))} for x, y in starts],
        "prior": {
            "peaks": [
                {
                    "centre": [draw(st.integers(1, w)), draw(st.integers(1, h))],
                    "height": 1,
                    "width": draw(st.floats(1.0, 4.0)),
                }
                for _ in range(n)
            ]
        },
        "targets": [{"cell": [x + 1, y + 1], "priority": 1, "peak": i} for i, (x, y) in enumerate(targets)],
    }
    if draw(st.booleans()):  # each UAV on its own view, reports lost in bursts and out of range
        doc["comms"] = LOSSY
        doc["teammates"] = {"policy": draw(st.sampled_from(["naive", "olfo"]))}
    return parse_scenario(doc)


def found(scenario: Scenario, planner: str, **options: Any) -> set[int]:
    result = run_mission(scenario, planner, options, mode="auto", with_bounds=False)
    return {t["id"] for t in result.targets if t["found_step"] is not None}


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(missions(), st.sampled_from([0.0, 0.25, 1.0]))
def test_every_target_es_finds_the_guarded_planner_finds(scenario: Scenario, spare: float) -> None:
    """Whatever share of spare steps it searches on (0: every step the bound allows)."""
    assert found(scenario, "es") <= found(scenario, "guarded", spare=spare)


def wrong_prior(k_max: int | None = None) -> Scenario:
    """A 20x20 grid, 4 UAVs at the corners, both peaks in one corner and both targets in the
    opposite one: a prior that sends every planner that trusts it the wrong way."""
    doc: dict[str, Any] = {
        "name": "wrong-prior",
        "grid": {"width": 20, "height": 20},
        "vehicles": [
            {"start": [1, 1], "heading": 45},
            {"start": [20, 1], "heading": 135},
            {"start": [1, 20], "heading": 315},
            {"start": [20, 20], "heading": 225},
        ],
        "prior": {"peaks": [{"centre": [3, 3], "height": 2, "width": 2}, {"centre": [6, 3], "height": 1, "width": 2}]},
        "targets": [{"cell": [13, 18], "priority": 2, "peak": 0}, {"cell": [19, 12], "priority": 1, "peak": 1}],
    }
    if k_max is not None:
        doc["k_max"] = k_max
    return parse_scenario(doc)


def test_where_es_has_no_slack_the_guarded_planner_flies_es() -> None:
    """At the corners with k_max the quadrant's size, ES's sweep takes every step: so does
    the guarded planner's (any other flight leaves a cell ES senses unsensed)."""
    scenario = load_scenario("default")
    es, guarded = [], []
    run_mission(scenario, "es", mode="auto", with_bounds=False, record_plans=es)
    run_mission(scenario, "guarded", mode="auto", with_bounds=False, record_plans=guarded)
    assert [[p.wanted_heading for p in step] for step in guarded] == [[p.wanted_heading for p in step] for step in es]


def test_with_slack_the_guarded_planner_searches_then_sweeps_what_is_left() -> None:
    """Twice ES's horizon: the guarded team follows horizon's search while the certificate
    allows, finds both targets of the wrong prior where horizon alone runs out of steps,
    and falls back to the sweep only when the steps left demand it."""
    tight = wrong_prior()
    assert found(tight, "es") == {0, 1}
    roomy = wrong_prior(k_max=2 * tight.public.k_max)
    plans: list[Any] = []
    result = run_mission(roomy, "guarded", mode="auto", with_bounds=False, record_plans=plans)
    assert result.all_found
    behaviours = [p.behaviour for step in plans for p in step]
    assert behaviours[: 4 * 10] == ["RH"] * 40  # horizon's search first
    assert "ES" in behaviours  # and the sweep once the steps ran short


def test_the_guard_is_what_keeps_the_targets() -> None:
    """On the wrong prior at ES's horizon, horizon alone misses a target ES finds; guarded does not."""
    scenario = wrong_prior()
    assert found(scenario, "es") == {0, 1}
    assert found(scenario, "horizon") != {0, 1}
    assert found(scenario, "guarded") == {0, 1}


def test_the_guarded_planner_takes_horizons_options_by_name() -> None:
    public = load_scenario("default").public
    assert planner_options("guarded") == (*planner_options("horizon"), "spare")
    planner = create_planner("guarded", public, horizon=2, spare=0.5)
    assert isinstance(planner, GuardedPlanner) and planner.config.horizon == 2 and planner.spare == 0.5
    for bad in (-0.1, 1.5, "x"):
        with pytest.raises(PlannerOptionError, match="spare"):
            create_planner("guarded", public, spare=bad)


def test_the_reference_is_es_flight_from_the_first_state_seen() -> None:
    """The reference is ES's own flight: its cells are the ones ES senses, step for step."""
    scenario = load_scenario("default")
    plans: list[Any] = []
    run_mission(scenario, "es", mode="auto", with_bounds=False, record_plans=plans)
    planner = create_planner("guarded", scenario.public)
    assert isinstance(planner, GuardedPlanner)
    first = plans[0]
    view = TeamView(0, _belief(scenario), tuple(p.start for p in first))
    for p in first:
        ref = planner.certificate.reference(p.start, view.step)
        flown = [step[p.vehicle_id].start.cell for step in plans]
        assert [(int(x), int(y)) for x, y in zip(ref.xs[: len(flown)], ref.ys[: len(flown)], strict=True)] == flown


def _belief(scenario: Scenario) -> Any:
    from uav_coop.search.maps import SearchBelief

    pub = scenario.public
    return SearchBelief(pub.peaks, pub.width, pub.height)
