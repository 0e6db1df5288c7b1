"""The ``horizon`` planner: its posteriors, cost-to-go, allocation and missions."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from uav_coop.scenario import load_scenario, parse_scenario
from uav_coop.search import bounds
from uav_coop.search.horizon import HorizonPlanner, _allocate, cost_to_go, target_posteriors
from uav_coop.search.kinematics import MAX_TURN, N_HEADINGS, admissible_moves, turn_between
from uav_coop.search.maps import SearchBelief
from uav_coop.search.planners import PlannerOptionError, TeamView, VehicleState, create_planner
from uav_coop.sim.runner import run_mission
from uav_coop.sim.world import World
from uav_coop.studies import montecarlo as mc


def test_cost_to_go_is_the_exact_travel_time_under_the_turn_limit():
    """Away from the grid's edges the table equals a breadth-first search over the mission's
    own state graph (bounds.travel_times), for every heading and offset up to 6 cells."""
    r = 6
    table = cost_to_go(r)
    centre = (20, 20)
    for h in range(N_HEADINGS):
        times = bounds.travel_times([(centre, h)], 41, 41)[0].min(axis=0)  # (W, H), any arrival heading
        for ox in range(-r, r + 1):
            for oy in range(-r, r + 1):
                goal = (centre[0] - ox, centre[1] - oy)
                assert table[h, r + ox, r + oy] == times[goal], (h, ox, oy)


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 7), st.integers(-8, 8), st.integers(-8, 8))
def test_cost_to_go_obeys_bellman(h, ox, oy):
    """One step lowers the time to the goal by at most one, and the best step by exactly one."""
    r = 10
    table = cost_to_go(r)
    here = table[h, r + ox, r + oy]
    assert here >= max(abs(ox), abs(oy))
    if here == 0:
        return
    nexts = [table[nh, r + ox + nx - 0, r + oy + ny] for (nx, ny), nh in _moves(h)]
    assert min(nexts) == here - 1
    assert all(n >= here - 1 for n in nexts)


def _moves(h):
    from uav_coop.search.kinematics import HEADING_VECTORS

    out = []
    for turn in range(-MAX_TURN, MAX_TURN + 1):
        nh = (h + turn) % N_HEADINGS
        out.append((HEADING_VECTORS[nh], nh))
    return out


def test_each_target_posterior_sums_to_one_on_the_unsensed_cells():
    s = load_scenario("default")
    belief = SearchBelief(s.public.peaks, 50, 50)
    for x in range(35, 45):
        for y in range(35, 45):
            belief.sense((x, y), None)  # the core of peak 0, sensed empty
    peaks, post = target_posteriors(belief, 1e-5)
    assert peaks == [0, 1, 2]
    np.testing.assert_allclose(post.sum(axis=(1, 2)), 1.0)
    assert (post[:, belief.cleared] == 0).all()
    # Peak 0 keeps its whole weight on what is left: the cells just outside the searched square.
    assert post[0][34, 39] > post[0][30, 39] > post[0][20, 39]
    belief.flatten(1)
    peaks, post = target_posteriors(belief, 1e-5)
    assert peaks == [0, 2] and post.shape == (2, 50, 50)


@settings(max_examples=80, deadline=None)
@given(st.integers(1, 6), st.integers(1, 4), st.data())
def test_allocation_gives_every_target_a_vehicle_before_any_gets_two(m, n, data):
    best = np.array(data.draw(st.lists(st.floats(1e-12, 1.0), min_size=m * n, max_size=m * n))).reshape(m, n)
    assigned = _allocate(best)
    assert len(assigned) == m and all(0 <= a < n for a in assigned)
    counts = np.bincount(assigned, minlength=n)
    assert counts.max() - counts.min() <= 1 if m >= n else counts.max() == 1


def test_every_planned_first_step_is_an_admissible_move_and_plans_are_deterministic():
    s = load_scenario("default")
    results = []
    for _ in range(2):
        world = World(s.public, s.truth)
        planner = create_planner("horizon", s.public)
        belief = SearchBelief(s.public.peaks, 50, 50)
        flown = []
        for _ in range(60):
            for r in world.sense():
                belief.sense(r.cell, r.found_peak)
            states = tuple(world.states[v] for v in sorted(world.states))
            plans = planner.plan(TeamView(world.step, belief, states))
            for p in plans:
                if not belief.remaining_peaks:  # all found: every vehicle holds its course
                    assert p.trajectory == () and p.wanted_heading == p.start.heading
                    continue
                moves = dict((h, c) for c, h in admissible_moves(p.start.cell, p.start.heading, 50, 50))
                assert abs(turn_between(p.start.heading, p.wanted_heading)) <= MAX_TURN
                assert moves[p.wanted_heading] == p.trajectory[0] == p.goal
            world.advance({p.vehicle_id: p.wanted_heading for p in plans})
            flown.append(tuple(world.states[v].cell for v in sorted(world.states)))
        results.append(flown)
    assert results[0] == results[1]


def test_horizon_finds_the_default_targets_sooner_than_mppp_and_es():
    s = load_scenario("default")
    steps = {name: run_mission(s, name, with_bounds=False, mode="shared") for name in ("es", "mppp", "horizon")}
    assert steps["horizon"].all_found
    assert steps["horizon"].steps < steps["mppp"].steps < steps["es"].steps


def test_horizon_finds_targets_three_widths_from_their_peaks():
    """Where MPPP gives up (the prior's mass is spent), the posterior widens the search."""
    base = load_scenario("default")
    config = mc.MonteCarloConfig()
    for index in range(3):
        scenario = mc.configuration_scenario(base, config, index, 3.0)
        result = run_mission(scenario, "horizon", with_bounds=False, mode="shared")
        assert result.all_found, index
        assert result.steps < 625


def test_a_wrong_prior_falls_back_to_covering_the_grid():
    """The only peak is in one corner, the target in the opposite one: the uniform part of the
    posterior takes over once the peak is searched, and the team covers its way there."""
    doc = {
        "name": "wrong-prior",
        "grid": {"width": 20, "height": 20},
        "k_max": 400,
        "vehicles": [{"start": [1, 1], "heading": 45}, {"start": [20, 1], "heading": 135}],
        "prior": {"peaks": [{"centre": [3, 3], "height": 1, "width": 2}]},
        "targets": [{"cell": [19, 19], "priority": 1}],
    }
    result = run_mission(parse_scenario(doc, "<test>"), "horizon", with_bounds=False, mode="shared")
    assert result.all_found
    # Two vehicles would need 200 steps to split the grid perfectly; the greedy cover leaves
    # holes it comes back for, but stays well inside the mission.
    assert result.steps < 0.75 * 400


def test_one_vehicle_and_more_vehicles_than_cells_worth_planning():
    doc = {
        "name": "solo",
        "grid": {"width": 8, "height": 6},
        "vehicles": [{"start": [1, 1], "heading": 0}],
        "prior": {"peaks": [{"centre": [6, 5], "height": 1, "width": 1}, {"centre": [2, 5], "height": 1, "width": 1}]},
        "targets": [{"cell": [6, 4], "priority": 1}, {"cell": [1, 6], "priority": 1}],
    }
    result = run_mission(parse_scenario(doc, "<test>"), "horizon", with_bounds=False, mode="shared")
    assert result.all_found


@pytest.mark.parametrize(
    "options, message",
    [
        ({"horizon": 0}, "horizon must be an integer in 1..6"),
        ({"horizon": 2.5}, "horizon must be an integer in 1..6"),
        ({"epsilon": 1.0}, r"epsilon must be in \(0, 1\)"),
        ({"travel_power": 0}, r"travel_power must be in \(0, 20\]"),
        ({"step_discount": 1.5}, r"step_discount must be in \(0, 1\]"),
        ({"edge_bonus": -1}, "edge_bonus must be a finite number >= 0"),
        ({"sharpness": float("nan")}, "sharpness must be a finite number >= 0"),
        ({"others_weight": "a lot"}, "horizon planner options must be numbers"),
        ({"depth": 3}, r"planner 'horizon': unknown option 'depth' \(valid: horizon, epsilon,"),
    ],
)
def test_bad_options_are_refused_naming_the_option(options, message):
    with pytest.raises(PlannerOptionError, match=message):
        create_planner("horizon", load_scenario("default").public, **options)


def test_options_are_taken_and_change_the_flight():
    s = load_scenario("default")
    planner = create_planner("horizon", s.public, horizon=2, sharpness=3)
    assert isinstance(planner, HorizonPlanner) and planner.config.horizon == 2
    a = run_mission(s, "horizon", {"horizon": 2}, with_bounds=False, mode="shared")
    b = run_mission(s, "horizon", with_bounds=False, mode="shared")
    assert a.all_found and b.all_found
    assert [t["found_step"] for t in a.targets] != [t["found_step"] for t in b.targets]


def test_plan_for_only_needs_the_vehicles_before_it():
    s = load_scenario("default")
    belief = SearchBelief(s.public.peaks, 50, 50)
    states = tuple(VehicleState(i, v.start, v.heading) for i, v in enumerate(s.public.vehicles))
    view = TeamView(0, belief, states)
    team = create_planner("horizon", s.public).plan(view)
    for p in team:
        mine = create_planner("horizon", s.public).plan_for(view, p.vehicle_id)
        assert (mine.wanted_heading, mine.trajectory, mine.claimed_peak) == (
            p.wanted_heading,
            p.trajectory,
            p.claimed_peak,
        )


@pytest.mark.parametrize("policy", ["naive", "olfo"])
def test_horizon_plans_on_each_uavs_own_view_under_lossy_links(policy):
    """One agent per UAV over the lossy scenario's bursty, range-limited links: each plans on
    what reached it, with stale teammates as they were (naive) or predicted (OLFO)."""
    from dataclasses import replace as dc_replace

    from uav_coop.estimation.teammates import TeammateModel

    s = load_scenario("lossy")
    result = run_mission(s, "horizon", teammates=dc_replace(TeammateModel(), policy=policy))
    assert result.teammates == policy and result.all_found
    assert result.messages["totals"]["dropped_loss"] > 0  # the views did differ
    mppp = run_mission(s, "mppp", teammates=dc_replace(TeammateModel(), policy=policy))
    assert result.steps < mppp.steps


def test_a_vehicle_leaves_the_cell_where_it_found_its_target():
    """The found target's cell is sensed like any other: it used to keep a small posterior
    (its uniform part) and hold the vehicle that found it there, circling, while the other
    target waited 80 cells away."""
    doc = {
        "name": "strip",
        "grid": {"width": 100, "height": 10},
        "vehicles": [{"start": [1, 1], "heading": 0}, {"start": [100, 10], "heading": 180}],
        "prior": {
            "peaks": [{"centre": [50, 5], "height": 1, "width": 3}, {"centre": [90, 2], "height": 2, "width": 3}]
        },
        "targets": [{"cell": [60, 8], "priority": 1}, {"cell": [95, 9], "priority": 1}],
    }
    s = parse_scenario(doc, "<test>")
    rec = []
    result = run_mission(s, "horizon", with_bounds=False, mode="shared", record_plans=rec)
    assert result.all_found and result.steps < s.public.k_max // 2
    found_at = next(t["found_step"] for t in result.targets if t["found_step"] < result.steps)
    later = [p.start.cell for plans in rec[found_at + 1 :] for p in plans if p.vehicle_id == 1]
    assert len(set(later)) > 0.8 * len(later)  # it moved on: hardly a cell twice


def test_cells_a_teammate_is_only_predicted_to_cover_keep_their_probability():
    """OLFO's planning copy marks a stale teammate's predicted cells visited, not sensed: the
    target may still be there, so the posterior keeps them; sensing them empties them."""
    s = load_scenario("default")
    belief = SearchBelief(s.public.peaks, 50, 50)
    belief.assume_visited([(39, 39), (39, 40)])
    _, post = target_posteriors(belief, 1e-5)
    assert post[0][39, 39] > 0 and post[0][39, 40] > 0
    belief.sense((39, 39), None)
    _, post = target_posteriors(belief, 1e-5)
    assert post[0][39, 39] == 0 and post[0][39, 40] > 0
