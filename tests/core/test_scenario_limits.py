"""Scenario files nobody vouches for: the loader refuses what is too big, too deep, too
aliased or ambiguous with one line per problem (ScenarioError, exit 2 from the CLI), bounded
in memory, and never with another exception, whatever the document holds."""

from __future__ import annotations

import contextlib
import copy
import os
import tracemalloc
from pathlib import Path

import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from uav_coop import safe_yaml
from uav_coop import scenario_fields as fields
from uav_coop.cli import main
from uav_coop.scenario import ScenarioError, load_scenario, parse_scenario, scenario_to_dict

REPO = Path(__file__).resolve().parents[2]
DEFAULT = yaml.safe_load((REPO / "src/uav_coop/uav_coop/scenarios/default.yaml").read_text())


def billion_laughs(levels: int = 9) -> str:
    lines = ["a0: &a0 [lol, lol, lol, lol, lol, lol, lol, lol, lol]"]
    for k in range(1, levels):
        refs = ", ".join([f"*a{k - 1}"] * 9)
        lines.append(f"a{k}: &a{k} [{refs}]")
    return "\n".join(lines) + "\n"


def refused(tmp_path: Path, text: str | bytes) -> str:
    path = tmp_path / "bad.yaml"
    path.write_bytes(text if isinstance(text, bytes) else text.encode())
    with pytest.raises(ScenarioError) as err:
        load_scenario(path)
    return "\n".join(err.value.problems)


def test_an_alias_bomb_is_refused_without_building_it(tmp_path):
    tracemalloc.start()
    try:
        message = refused(tmp_path, billion_laughs())
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert "aliases" in message
    assert peak < 20e6  # its expansion would be 9**9 strings


def test_a_few_aliases_are_still_fine():
    assert safe_yaml.load("a: &x [1, 2]\nb: *x\n") == {"a": [1, 2], "b": [1, 2]}


@pytest.mark.parametrize(
    "text",
    [
        "grid: " + "[" * 3000 + "]" * 3000,
        "grid: " + "{a: " * 2000 + "1" + "}" * 2000,
        "".join(" " * i + f"k{i}:\n" for i in range(200)) + " " * 200 + "v\n",
    ],
    ids=["flow sequences", "flow mappings", "block mappings"],
)
def test_deep_nesting_is_refused_naming_the_line_not_a_recursion_error(tmp_path, text):
    message = refused(tmp_path, text)
    assert f"nested deeper than {safe_yaml.YamlLimits().max_depth} levels" in message
    assert "line " in message


def test_duplicate_keys_are_refused_naming_both_places(tmp_path):
    text = (REPO / "src/uav_coop/uav_coop/scenarios/default.yaml").read_text() + "seed: 7\n"
    message = refused(tmp_path, text)
    assert "duplicate key 'seed'" in message and "first at line" in message


def test_a_file_too_big_and_a_device_are_refused_before_reading_them(tmp_path):
    assert "bytes a scenario may have" in refused(tmp_path, b"#" * (safe_yaml.YamlLimits().max_bytes + 10))
    if Path("/dev/zero").exists():
        with pytest.raises(ScenarioError, match="not a regular file"):
            load_scenario("/dev/zero")
    fifo = tmp_path / "fifo.yaml"
    os.mkfifo(fifo)
    with pytest.raises(ScenarioError, match="not a regular file"):
        load_scenario(fifo)


def doc_with(**changes) -> dict:
    doc = copy.deepcopy(DEFAULT)
    doc.update(changes)
    return doc


@pytest.mark.parametrize(
    ("doc", "message"),
    [
        (doc_with(grid={"width": 100000, "height": 100000}), "grid.width: must be at most 4000"),
        (doc_with(grid={"width": 4000, "height": 4000}), "more than the 4000000 a scenario may have"),
        (doc_with(grid={"width": 2000, "height": 2000}, k_max=None), "k_max: must be an integer"),
        (doc_with(k_max=10**9), "k_max: must be at most 100000"),
        (doc_with(vehicles=[{"start": [1, 1]}] * 300), "vehicles: lists 300 items, more than the 256"),
        (doc_with(radio={"resend_window": 10**7}), "radio.resend_window: must be at most"),
        (doc_with(teammates={"max_order": 40}), "teammates.max_order: must be at most 6"),
        (doc_with(teammates={"thresholds": list(range(1, 100))}), "teammates.thresholds: lists 99 items"),
        (doc_with(comms={"delay": {"max_steps": 10**6}}), "comms.delay.max_steps: must be at most 1000"),
    ],
)
def test_sizes_beyond_the_limits_are_refused_naming_the_field(doc, message):
    with pytest.raises(ScenarioError) as err:
        parse_scenario(doc)
    assert message in str(err.value)


def test_a_default_horizon_beyond_the_limit_asks_for_k_max():
    doc = doc_with(grid={"width": 2000, "height": 2000}, vehicles=[{"start": [1, 1]}])
    doc.pop("k_max", None)
    doc["prior"] = {"peaks": [{"centre": [10, 10], "height": 1}]}
    doc["targets"] = [{"cell": [12, 12]}]
    with pytest.raises(ScenarioError, match=r"k_max: the default .* give k_max"):
        parse_scenario(doc)


def test_two_uavs_on_one_start_cell_are_refused():
    doc = copy.deepcopy(DEFAULT)
    doc["vehicles"][2]["start"] = list(doc["vehicles"][0]["start"])
    with pytest.raises(ScenarioError, match=r"vehicles\[2\]\.start: the same cell as vehicles\[0\]\.start"):
        parse_scenario(doc)


def test_the_limits_are_the_schemas():
    schema = fields.json_schema()
    grid = schema["properties"]["grid"]["properties"]
    assert grid["width"]["maximum"] == fields.MAX_GRID_SIDE
    assert schema["properties"]["vehicles"]["maxItems"] == fields.MAX_VEHICLES
    assert schema["properties"]["k_max"]["maximum"] == fields.MAX_STEPS


@pytest.mark.parametrize("text", [billion_laughs(), "a: " + "[" * 500 + "]" * 500, "a: 1\na: 2\n"])
def test_the_cli_says_one_line_and_exits_2(tmp_path, capsys, text):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    assert main(["check", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("uavcoop: invalid scenario") and "Traceback" not in err
    assert len(err.strip().splitlines()) == 2  # the file, then its one problem


# --- fuzzing the loader ------------------------------------------------------------------------

LEAVES = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(min_value=-(2**70), max_value=2**70),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=8),
)
VALUES = st.recursive(
    LEAVES,
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=6), inner, max_size=4),
    max_leaves=12,
)


def _paths(value, prefix=()):
    yield prefix
    if isinstance(value, dict):
        for k, v in value.items():
            yield from _paths(v, (*prefix, k))
    elif isinstance(value, list):
        for i, v in enumerate(value):
            yield from _paths(v, (*prefix, i))


BASES = [scenario_to_dict(load_scenario(name)) for name in ("default", "relay", "ingress")]
PATHS = [(b, p) for b, base in enumerate(BASES) for p in _paths(base) if p]


@settings(max_examples=600)
@given(st.sampled_from(PATHS), VALUES)
def test_any_value_in_any_field_is_a_scenario_or_a_scenario_error(where, value):
    base, path = where
    doc = copy.deepcopy(BASES[base])
    node = doc
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value
    try:
        parse_scenario(doc)
    except ScenarioError as exc:
        assert exc.problems and all(":" in p for p in exc.problems)


@settings(max_examples=300)
@given(st.text(max_size=200))
def test_any_text_is_a_scenario_or_a_scenario_error(text):
    with contextlib.suppress(ScenarioError, safe_yaml.YamlLimitError, yaml.YAMLError):
        parse_scenario(safe_yaml.load(text))
