"""The in-process mission: determinism, results.json, consistency with the kinematics."""

import itertools
import json
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from uav_coop.model import Truth
from uav_coop.scenario import load_scenario
from uav_coop.search.kinematics import HEADING_VECTORS, turn_between
from uav_coop.sim.results import RESULTS_FORMAT, Knowledge, belief_divergence
from uav_coop.sim.runner import run_mission


def test_same_scenario_and_seed_give_the_same_mission_bit_for_bit():
    s = load_scenario("default")
    for planner in ("es", "ppp", "mppp"):
        a = json.dumps(run_mission(s, planner).mission_dict(), sort_keys=True)
        b = json.dumps(run_mission(s, planner).mission_dict(), sort_keys=True)
        assert a == b


def test_default_mission_finds_all_targets_and_reports_consistently(tmp_path):
    s = load_scenario("default")
    r = run_mission(s, "mppp")
    assert r.all_found and r.credits == r.max_credits == 6
    assert r.steps == max(t["found_step"] for t in r.targets)
    for t in r.targets:  # the finder stood on the target cell at that step
        x, y, _ = r.trajectories[t["found_by"]][t["found_step"]]
        assert [x, y] == t["cell"]
    for traj in r.trajectories:
        assert len(traj) == r.steps + 1
        for (x0, y0, h0), (x1, y1, h1) in itertools.pairwise(traj):
            assert (x1 - x0, y1 - y0) == HEADING_VECTORS[h1 // 45]
            assert abs(turn_between(h0 // 45, h1 // 45)) <= 3
    r.write(tmp_path / "results.json")
    doc = json.loads((tmp_path / "results.json").read_text())
    assert doc["format"] == RESULTS_FORMAT
    for key in ("scenario", "seed", "planner", "steps", "all_found", "credits", "targets", "vehicles", "timing"):
        assert key in doc
    assert set(doc["targets"][0]) == {"id", "priority", "cell", "found_step", "found_by"}
    assert {"planner_ms_per_step_mean", "planner_ms_per_step_p99"} <= set(doc["timing"])
    assert doc["bounds"]["oracle_makespan"] <= doc["steps"]


def test_planners_never_see_the_truth():
    """Two worlds with the same public information and different targets: the plans are
    the same step for step until the first detection, which only the world can cause."""
    s = load_scenario("default")
    moved = replace(s, truth=Truth(tuple(replace(t, cell=(t.cell[0], t.cell[1] - 2)) for t in s.truth.targets)))
    plans_a, plans_b = [], []
    ra = run_mission(s, "mppp", record_plans=plans_a, with_bounds=False)
    rb = run_mission(moved, "mppp", record_plans=plans_b, with_bounds=False)
    first = min(min(t["found_step"] for t in ra.targets), min(t["found_step"] for t in rb.targets))
    for k in range(first):
        assert [(p.vehicle_id, p.goal, p.wanted_heading) for p in plans_a[k]] == [
            (p.vehicle_id, p.goal, p.wanted_heading) for p in plans_b[k]
        ]
    assert ra.trajectories != rb.trajectories  # and afterwards they do differ


@given(
    st.integers(1, 12).flatmap(
        lambda n: st.lists(
            st.lists(st.booleans(), min_size=12, max_size=12).map(lambda b: np.array(b).reshape(3, 4)),
            min_size=n,
            max_size=n,
        )
    )
)
def test_belief_divergence_is_the_mean_pairwise_jaccard_distance_and_the_mean_gap(visited):
    """The matrix-product form equals the definition, pair by pair, bit for bit."""
    union = np.logical_or.reduce(visited)
    total = int(union.sum())
    pairs = [
        int(np.logical_xor(a, b).sum()) / int(np.logical_or(a, b).sum()) if np.logical_or(a, b).any() else 0.0
        for k, a in enumerate(visited)
        for b in visited[k + 1 :]
    ]
    if total == 0 or len(visited) < 2:
        expected = (0.0, 0.0)
    else:
        expected = (float(np.mean(pairs)), float(np.mean([(total - int(v.sum())) / total for v in visited])))
    assert belief_divergence(visited) == expected


@given(st.integers(1, 9), st.lists(st.tuples(st.integers(0, 8), st.integers(0, 3), st.integers(0, 4)), max_size=80))
def test_the_worlds_running_knowledge_counts_give_belief_divergence_of_its_masks(n, events):
    """The engine keeps the counts up to date per learned cell; at every step they must give
    what the definition gives on the UAVs' maps (repeats and unknown senders included)."""
    knowledge = Knowledge(n)
    for uav, x, y in events:
        knowledge.learn(uav % n, (x, y))
        assert knowledge.divergence() == belief_divergence(knowledge.masks(4, 5))


@pytest.mark.parametrize(("name", "flown"), [("default", 40), ("ingress", 5), ("ingress", 165)])
def test_a_mission_stopped_part_way_leaves_what_it_had_flagged_partial(name, flown):
    from uav_coop.cli.report import mission_summary_lines
    from uav_coop.sim.mission import Mission
    from uav_coop.sim.runner import LocalTeam, Payload, fly, run_ingress

    scenario = load_scenario(name)
    whole = run_ingress(scenario) if scenario.transit is not None else run_mission(scenario)
    assert "partial" not in whole.to_dict()  # a complete result carries no flag
    mission: Mission[Payload] = Mission(scenario)
    team = LocalTeam(mission)
    fly(mission, team, max_steps=flown)
    assert not mission.done
    doc = mission.partial_result("a test stopped it").to_dict()
    part = doc["partial"]
    assert part == {"reason": "a test stopped it", "phase": mission.phase, "step": mission.step}
    if mission.phase == "search":
        # The mission so far is a prefix of the whole one (same seed): trajectories and finds.
        k = mission.step
        assert 0 < k < whole.steps and doc["steps"] == k
        assert (doc.get("transit") is None) == (scenario.transit is None)
        for a, b in zip(doc["vehicles"], whole.to_dict()["vehicles"], strict=True):
            assert a["trajectory"] == b["trajectory"][: k + 1]
        for a, b in zip(doc["targets"], whole.targets, strict=True):
            assert a["found_step"] == (b["found_step"] if (b["found_step"] or k + 1) <= k else None)
    else:
        assert doc["steps"] == 0 and "transit" not in doc
    assert any(line.startswith("  PARTIAL: the mission was stopped") for line in mission_summary_lines(doc))
    # Stopping is not finishing: the mission flies on to the same end as the whole one.
    fly(mission, team)
    assert mission.result().mission_dict() == whole.mission_dict()
