"""The repository's surface: a short README, docs whose tables are rendered from the
committed results (stale ones fail), relative links that resolve, and the scenario JSON
Schema generated from the loader's own field description."""

from __future__ import annotations

import json
import re
import shutil
import sys
from pathlib import Path

import jsonschema
import pytest
import yaml

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO / "tests" / "bench"))
import tables  # noqa: E402

from uav_coop import scenario_fields  # noqa: E402
from uav_coop.comms.channels import PathLossSpec  # noqa: E402
from uav_coop.scenario import FORAGING_GAINS, ScenarioError, parse_scenario  # noqa: E402

SCENARIOS = sorted((REPO / "src/uav_coop/uav_coop/scenarios").glob("*.yaml"))


def test_the_readme_is_the_front_door_at_most_200_lines():
    lines = (REPO / "README.md").read_text().splitlines()
    assert len(lines) <= 200
    text = "\n".join(lines)
    for needed in ("ros2_ws/run_mission.sh", "ros2_ws/test.sh", "docs/"):
        assert needed in text


def test_every_generated_table_equals_its_rendering_from_the_committed_results():
    assert tables.stale() == []


def test_a_result_changed_without_its_table_is_caught(tmp_path):
    results = tmp_path / "results"
    shutil.copytree(tables.RESULTS, results)
    shutil.copytree(REPO / "docs", tmp_path / "docs")
    shutil.copy(REPO / "README.md", tmp_path / "README.md")
    assert tables.stale(results, tmp_path) == []
    doc = json.loads((results / "planner.json").read_text())
    doc["planner"][0]["ms_per_vehicle_step_mean"] += 1.0
    (results / "planner.json").write_text(json.dumps(doc))
    problems = tables.stale(results, tmp_path)
    assert any("planner.md" in p for p in problems)
    assert any("docs/benchmarks.md" in p and "'planner'" in p for p in problems)
    tables.stale(results, tmp_path, write=True)
    assert tables.stale(results, tmp_path) == []
    assert f"{doc['planner'][0]['ms_per_vehicle_step_mean']:.3f}" in (tmp_path / "docs/benchmarks.md").read_text()


def test_an_unknown_generated_block_is_named(tmp_path):
    shutil.copytree(REPO / "docs", tmp_path / "docs")
    (tmp_path / "README.md").write_text("<!-- generated: no-such-table -->\nx\n<!-- end generated -->\n")
    assert any("unknown generated block 'no-such-table'" in p for p in tables.stale(tables.RESULTS, tmp_path))


LINK = re.compile(r"\]\(([^)#\s]+)(?:#[^)]*)?\)")


@pytest.mark.parametrize("doc", tables.documents(), ids=lambda p: p.name)
def test_every_relative_link_resolves(doc):
    missing = [
        target for target in LINK.findall(doc.read_text()) if "://" not in target and not (doc.parent / target).exists()
    ]
    assert not missing, f"{doc.name}: links to missing files {missing}"


def _validator() -> jsonschema.Draft202012Validator:
    schema = json.loads((REPO / "docs/scenario.schema.json").read_text())
    jsonschema.Draft202012Validator.check_schema(schema)
    return jsonschema.Draft202012Validator(schema)


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.name)
def test_every_shipped_scenario_validates_against_the_schema(path):
    errors = [
        f"{'.'.join(map(str, e.path))}: {e.message}" for e in _validator().iter_errors(yaml.safe_load(path.read_text()))
    ]
    assert errors == []


@pytest.mark.parametrize(
    ("edit", "where"),
    [
        (lambda d: d.update(grid={"width": 1, "height": 50}), "grid"),
        (lambda d: d.update(colour="red"), ""),
        (lambda d: d["vehicles"][0].update(heading=30), "vehicles"),
        (lambda d: d.update(comms={"loss": 1.5}), "comms"),
        (lambda d: d.update(teammates={"policy": "psychic"}), "teammates"),
        (lambda d: d.update(algorithm="ppp"), ""),
        (lambda d: d["targets"][0].pop("cell"), "targets"),
    ],
)
def test_the_schema_and_the_loader_both_refuse_a_bad_file(edit, where):
    doc = yaml.safe_load((REPO / "src/uav_coop/uav_coop/scenarios/default.yaml").read_text())
    edit(doc)
    errors = list(_validator().iter_errors(doc))
    assert errors and all(not where or where == str(e.absolute_path[0]) for e in errors if e.absolute_path)
    with pytest.raises(ScenarioError):
        parse_scenario(doc)


def test_the_loader_and_the_schema_describe_the_same_fields():
    assert scenario_fields.names("comms.path_loss") == set(PathLossSpec.__dataclass_fields__)
    assert scenario_fields.names("transit.foraging") == set(FORAGING_GAINS)
    assert {k for k, positive in FORAGING_GAINS.items() if positive} == set(scenario_fields.POSITIVE_GAINS)
    assert scenario_fields.names("transit.hostile[]") == {"centre", "intensity", "radius"}
    assert scenario_fields.names("transit.popup_areas[]") == {"centre", "probability", "intensity", "radius"}
    # Every field the schema names, the loader accepts: a file using all of them loads.
    doc = yaml.safe_load((REPO / "src/uav_coop/uav_coop/scenarios/ingress.yaml").read_text())
    doc["comms"]["path_loss"] = {k: 1.0 for k in PathLossSpec.__dataclass_fields__}
    doc["comms"]["delay"] = {"min_steps": 0, "max_steps": 1}
    doc["transit"]["foraging"] = {k: 1.0 for k in FORAGING_GAINS}
    doc["teammates"] = {"policy": "olfo", "thresholds": [1, 2], "max_order": 1, "order": 0, "predicted_sites": False}
    doc["radio"] = {"resend_window": 3}
    doc["description"] = "all fields"
    assert list(_validator().iter_errors(doc)) == []
    parse_scenario(doc)


def test_the_topic_table_in_docs_lists_every_topic_the_protocol_names():
    from uav_coop import protocol

    table = (REPO / "docs/ros.md").read_text()
    # The protocol's names are relative; the table names the default team's (namespace /).
    names = ["/" + getattr(protocol, n) for n in dir(protocol) if n.endswith("_TOPIC")]
    names += ["/" + getattr(protocol, n)(7).replace("uav7", "uavN") for n in dir(protocol) if n.endswith("_topic")]
    assert all(not n.startswith("//") for n in names), "protocol topic names are relative"
    missing = [name for name in names if f"| `{name}` |" not in table]
    assert not missing, f"docs/ros.md's topic table lacks {missing}"
