"""Scenario loading and validation: every problem named by its field."""

import pytest

from uav_coop.scenario import ScenarioError, load_scenario, parse_scenario, scenario_to_dict


def default_doc():
    return scenario_to_dict(load_scenario("default"))


def problems_of(doc):
    with pytest.raises(ScenarioError) as info:
        parse_scenario(doc, "test.yaml")
    return info.value.problems


def test_default_is_the_papers_figure_1_setup():
    s = load_scenario("default")
    pub = s.public
    assert (pub.width, pub.height, pub.k_max, len(pub.vehicles)) == (50, 50, 625, 4)
    assert [v.start for v in pub.vehicles] == [(0, 0), (49, 0), (0, 49), (49, 49)]
    assert {(p.centre[0] + 1, p.centre[1] + 1): p.height for p in pub.peaks} == {(40, 40): 3, (6, 46): 2, (50, 6): 1}
    assert all(p.width == 4 for p in pub.peaks)
    for t in s.truth.targets:  # one width from its peak centre
        c = pub.peaks[t.peak].centre
        assert ((t.cell[0] - c[0]) ** 2 + (t.cell[1] - c[1]) ** 2) ** 0.5 == 4
    assert parse_scenario(default_doc()) == s.__class__(**{**s.__dict__, "source": "<memory>"})


def test_public_info_holds_no_target_cells():
    s = load_scenario("default")
    cells = {t.cell for t in s.truth.targets}
    public_values = repr(s.public)
    assert not any(f"({x}, {y})" in public_values for x, y in cells)


def test_start_outside_the_grid_is_named():
    doc = default_doc()
    doc["vehicles"][2]["start"] = [51, 3]
    assert problems_of(doc) == [
        "vehicles[2].start: (51, 3) is outside the 50x50 grid (cells run from (1, 1) to (50, 50))"
    ]


@pytest.mark.parametrize(
    ("mutate", "expected"),
    [
        (lambda d: d.pop("grid"), "grid: is required"),
        (lambda d: d["grid"].update(width=1), "grid.width: must be at least 2, got 1"),
        (lambda d: d["grid"].update(height="big"), "grid.height: must be an integer, got str 'big'"),
        (lambda d: d["vehicles"][0].update(heading=30), "vehicles[0].heading: must be a multiple of 45 degrees"),
        (lambda d: d["prior"]["peaks"][1].update(width=0), "prior.peaks[1].width: must be positive, got 0"),
        (lambda d: d["targets"].pop(), "targets: needs one target per prior peak: 3 peaks, 2 targets"),
        (lambda d: d["targets"][1].update(peak=0), "targets[1].peak: peak 0 already has targets[0]"),
        (lambda d: d["targets"][0].update(cell=[3]), "targets[0].cell: must be a cell [x, y] of two integers"),
        (lambda d: d.update(planner="dijkstra"), "planner: unknown planner 'dijkstra'"),
        (lambda d: d.update(algorithm="ppp"), "algorithm: renamed: write planner"),
        (lambda d: d.update(k_max=0), "k_max: must be at least 1, got 0"),
        (lambda d: d.update(colour="red"), "colour: unknown field"),
        (lambda d: d["vehicles"][1].update(speed=3), "vehicles[1].speed: unknown field"),
        (lambda d: d.update(planner_options={"assignment": "random"}), "planner_options: assignment must be"),
        (lambda d: d.update(planner_options={"depth": 3}), "planner_options: planner 'mppp': "),
    ],
)
def test_each_mistake_is_reported_with_its_field(mutate, expected):
    doc = default_doc()
    mutate(doc)
    assert any(p.startswith(expected) for p in problems_of(doc)), problems_of(doc)


def test_all_problems_are_reported_at_once():
    doc = default_doc()
    doc["vehicles"][0]["start"] = [0, 0]
    doc["k_max"] = -1
    assert len(problems_of(doc)) == 2


def test_files_bad_yaml_missing_and_not_a_mapping(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("grid: {width: 50\nvehicles: []\n")
    with pytest.raises(ScenarioError, match=r"line \d+, column \d+: not valid YAML"):
        load_scenario(bad)
    with pytest.raises(ScenarioError, match="file not found"):
        load_scenario(tmp_path / "missing.yaml")
    listy = tmp_path / "list.yaml"
    listy.write_text("- 1\n- 2\n")
    with pytest.raises(ScenarioError, match="must be a mapping, got list"):
        load_scenario(listy)
    with pytest.raises(ScenarioError, match="is a directory"):
        load_scenario(tmp_path)


def test_border_team_spreads_vehicles_on_the_border_heading_inwards():
    from uav_coop.scenario import border_team

    team = border_team(30, 20, 6)
    starts = [tuple(v["start"]) for v in team]
    assert len(set(starts)) == 6
    assert all(x in (1, 30) or y in (1, 20) for x, y in starts)
    doc = default_doc()
    doc["grid"] = {"width": 30, "height": 20}
    doc["vehicles"] = team
    doc["prior"]["peaks"] = [{"centre": [5, 5], "height": 1}]
    doc["targets"] = [{"cell": [6, 6], "priority": 1}]
    doc["k_max"] = 100
    s = parse_scenario(doc)
    for v in s.public.vehicles:  # the first step along the heading stays on the grid
        dx, dy = [(1, 0), (1, 1), (0, 1), (-1, 1), (-1, 0), (-1, -1), (0, -1), (1, -1)][v.heading]
        assert 0 <= v.start[0] + dx < 30 and 0 <= v.start[1] + dy < 20
