"""Planners: merit assignment order (PPP/MPPP), exhaustive coverage, the registry."""

import numpy as np
import pytest

from uav_coop.model import Truth
from uav_coop.scenario import load_scenario, parse_scenario, scenario_to_dict
from uav_coop.search.maps import SearchBelief
from uav_coop.search.planners import (
    ExhaustivePlanner,
    Plan,
    Planner,
    PlannerOptionError,
    TeamView,
    VehicleState,
    create_planner,
    es_horizon,
    plan_toward,
    register_planner,
)
from uav_coop.sim.runner import run_mission
from uav_coop.sim.world import World


def team_view(scenario, belief=None):
    pub = scenario.public
    belief = belief or SearchBelief(pub.peaks, pub.width, pub.height)
    for v in pub.vehicles:
        belief.sense(v.start, None)
    states = tuple(VehicleState(i, v.start, v.heading) for i, v in enumerate(pub.vehicles))
    return TeamView(0, belief, states), belief


def by_order(plans):
    return [p.behaviour for p in plans]


@pytest.mark.parametrize("assignment", ["fixed", "nearest"])
def test_ppp_assigns_mp_then_d_then_expanded_d(assignment):
    s = load_scenario("default")
    view, belief = team_view(s)
    plans = create_planner("ppp", s.public, assignment=assignment).plan(view)
    assert by_order(plans) == ["C", "DS", "DS3", "DS4"]
    assert plans[0].goal == (39, 39)  # the (40, 40) peak is the highest: merit¹ = Mp
    assert plans[1].goal == tuple(int(v) for v in np.unravel_index(np.argmax(belief.distance()), (50, 50))) or (
        belief.distance()[plans[1].goal] == belief.distance().max()
    )
    # D^3 counts the first two plans' trajectories as visited: its maximum is not on them.
    expanded = belief.distance([c for p in plans[:2] for c in p.trajectory])
    assert expanded[plans[2].goal] == expanded.max()
    assert all(expanded[c] == 0 for p in plans[:2] for c in p.trajectory)
    if assignment == "fixed":
        assert [p.vehicle_id for p in plans] == [0, 1, 2, 3]
    else:  # the vehicle nearest the highest peak converges on it
        assert plans[0].vehicle_id == 3


def test_mppp_sends_one_vehicle_per_unfound_peak_then_drive_search():
    s = load_scenario("default")
    view, belief = team_view(s)
    plans = create_planner("mppp", s.public).plan(view)
    assert by_order(plans) == ["C", "C2", "C3", "DS"]
    assert sorted(p.claimed_peak for p in plans[:3]) == [0, 1, 2]  # each peak claimed once
    assert plans[3].claimed_peak is None
    centres = {p.centre for p in s.public.peaks}
    assert {p.goal for p in plans[:3]} == centres
    # After one target is found, N_t = 2: Mp, Mp², then D, then D^4.
    belief.sense(s.truth.targets[1].cell, 1)
    plans = create_planner("mppp", s.public).plan(view)
    assert by_order(plans) == ["C", "C2", "DS", "DS4"]
    assert 1 not in {p.claimed_peak for p in plans}


def sweep(scenario, steps):
    """Drive the ES planner and the world with no targets; the first step each cell is seen."""
    pub = scenario.public
    planner = create_planner("es", pub)
    world = World(pub, Truth(()))
    belief = SearchBelief(pub.peaks, pub.width, pub.height)
    first_seen = {s.cell: 0 for s in world.states.values()}
    for _ in range(steps):
        view = TeamView(world.step, belief, tuple(world.states[v] for v in sorted(world.states)))
        world.advance({p.vehicle_id: p.wanted_heading for p in planner.plan(view)})
        for state in world.states.values():
            first_seen.setdefault(state.cell, world.step)
    return first_seen


def test_exhaustive_search_visits_every_cell_of_50x50_within_625_steps():
    s = load_scenario("default")
    first_seen = sweep(s, 625)
    assert len(first_seen) == 2500
    assert max(first_seen.values()) <= 625 == es_horizon(50, 50, 4) == s.public.k_max
    assert isinstance(create_planner("es", s.public), ExhaustivePlanner)


@pytest.mark.parametrize(("w", "h", "starts"), [(30, 20, [(1, 1), (30, 20), (15, 10)]), (17, 9, [(1, 1), (17, 9)])])
def test_exhaustive_search_generalises_to_other_grids_and_teams(w, h, starts):
    doc = scenario_to_dict(load_scenario("default"))
    doc.update(grid={"width": w, "height": h}, k_max=w * h)
    doc["vehicles"] = [{"start": list(c), "heading": 0} for c in starts]
    doc["prior"] = {"peaks": [{"centre": [2, 2], "height": 1, "width": 2}]}
    doc["targets"] = [{"cell": [w, h], "priority": 1}]
    s = parse_scenario(doc)
    horizon = es_horizon(w, h, len(starts))
    first_seen = sweep(s, horizon + w + h)  # allow the transit to a block corner
    assert len(first_seen) == w * h


def test_a_user_planner_can_be_registered_and_run():
    @register_planner("test-straight-east")
    class StraightEast(Planner):
        name = "test-straight-east"

        def plan(self, view):
            w, h = self.public.width, self.public.height
            return [plan_toward(v, (w - 1, v.cell[1]), w, h, "EAST") for v in view.vehicles]

    s = load_scenario("default")
    result = run_mission(s, "test-straight-east", with_bounds=False)
    assert result.planner == "test-straight-east"
    assert all(t[1][0] == t[0][0] + 1 or t[0][0] == 50 for t in result.trajectories)
    with pytest.raises(ValueError, match="already registered"):
        register_planner("test-straight-east")(lambda public: StraightEast(public))


def test_unknown_planner_and_bad_option_are_reported():
    s = load_scenario("default")
    with pytest.raises(KeyError, match=r"available: .*mppp"):
        create_planner("nope", s.public)
    with pytest.raises(PlannerOptionError, match="assignment"):
        create_planner("ppp", s.public, assignment="random")
    with pytest.raises(PlannerOptionError, match=r"planner 'es': unknown option 'horizon' \(valid: none\)"):
        create_planner("es", s.public, horizon=3)


def test_plan_trajectory_is_the_straight_path_to_the_goal():
    p = plan_toward(VehicleState(0, (0, 0), 1), (5, 2), 10, 10, "C")
    assert isinstance(p, Plan)
    assert p.trajectory[-1] == (5, 2)
    assert len(p.trajectory) == 5  # Chebyshev distance, no turn needed beyond 45°


def test_expanded_distance_follows_the_plans_it_is_given():
    """merit() called outside plan(), with different plans, never returns a stale D^i."""
    s = load_scenario("default")
    view, belief = team_view(s)
    planner = create_planner("ppp", s.public)
    plans = planner.plan(view)
    other = [plan_toward(v, (25, 25), 50, 50, "X") for v in view.vehicles[:2]]
    for given in (plans[:2], other, plans[:3], [*other, plans[2]]):  # index >= 2: D^i
        _, grid = planner.merit(len(given), belief, given)
        expected = belief.distance([c for p in given for c in p.trajectory])
        np.testing.assert_array_equal(grid, expected)


@pytest.mark.parametrize("name", ["es", "ppp", "mppp", "horizon"])
def test_plan_for_one_vehicle_equals_its_part_of_the_team_plan(name):
    s = load_scenario("default")
    team_planner, own_planners = create_planner(name, s.public), [create_planner(name, s.public) for _ in range(4)]
    world = World(s.public, s.truth)
    belief = SearchBelief(s.public.peaks, 50, 50)
    for _ in range(40):
        for r in world.sense():
            belief.sense(r.cell, r.found_peak)
        view = TeamView(world.step, belief, tuple(world.states[v] for v in sorted(world.states)))
        team = {p.vehicle_id: p for p in team_planner.plan(view)}
        for vid, planner in enumerate(own_planners):
            mine = planner.plan_for(view, vid)
            assert (mine.goal, mine.wanted_heading, mine.behaviour, mine.trajectory) == (
                team[vid].goal,
                team[vid].wanted_heading,
                team[vid].behaviour,
                team[vid].trajectory,
            )
        world.advance({v: p.wanted_heading for v, p in team.items()})


def test_a_planner_names_the_options_it_takes_and_refuses_others_by_name():
    """An option a planner does not take is refused naming the ones it does (never Python's
    'unexpected keyword argument'); a planner taking **kwargs has no fixed list."""
    from uav_coop.search.planners import PlannerOptionError, planner_options

    public = load_scenario("default").public
    assert planner_options("mppp") == planner_options("ppp") == ("assignment",)
    assert planner_options("es") == ()
    with pytest.raises(
        PlannerOptionError, match=r"planner 'ppp': unknown option 'depth', 'speed' \(valid: assignment\)"
    ):
        create_planner("ppp", public, speed=2, depth=3)
    with pytest.raises(KeyError, match="unknown planner 'astar'"):
        planner_options("astar")
