"""uavcoop animate: a mission from results.json or a bag as a GIF, one frame as a PNG, and
the viewer configurations shipped in docs/viewers."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from PIL import Image

from uav_coop.bag.record import record_mission
from uav_coop.scenario import load_scenario
from uav_coop.studies.animate import frames_from_bag, frames_from_results

REPO = Path(__file__).resolve().parents[2]


def run_cli(*args):
    return subprocess.run([sys.executable, "-m", "uav_coop.cli", *args], capture_output=True, text=True, timeout=300)


@pytest.fixture(scope="module")
def lossy(tmp_path_factory):
    """The lossy scenario (links that drop) recorded in process, and its results.json."""
    tmp = tmp_path_factory.mktemp("lossy")
    result = record_mission(load_scenario("lossy"), tmp / "bag")
    (tmp / "results.json").write_text(json.dumps(result.to_dict()))
    return tmp, result


def test_frames_follow_the_mission(lossy):
    tmp, result = lossy
    scenario = load_scenario("lossy")
    from_results = frames_from_results(result.to_dict(), scenario)
    from_bag = frames_from_bag(tmp / "bag", scenario)
    assert len(from_results.frames) == result.steps + 1
    assert [f.step for f in from_bag.frames] == list(range(result.steps + 1))
    for a, b in zip(from_results.frames, from_bag.frames, strict=True):
        assert {u: p[:2] for u, p in a.poses.items()} == {u: p[:2] for u, p in b.poses.items()}
        assert a.found == b.found
    assert from_results.frames[-1].found == {t["id"] for t in result.targets if t["found_step"] is not None}
    links = [link for f in from_bag.frames for link in f.links]
    assert any(ok for *_, ok in links) and not all(ok for *_, ok in links), "a lossy mission delivers and drops"
    delivered = sum(ok for *_, ok in links)
    assert delivered <= result.messages["totals"]["delivered"]


@pytest.mark.processes
def test_a_gif_with_a_frame_per_step_and_a_png_of_one(lossy, tmp_path):
    tmp, result = lossy
    proc = run_cli("animate", str(tmp / "bag"), "--out", str(tmp_path / "m.gif"), "--every", "5")
    assert proc.returncode == 0, proc.stderr
    with Image.open(tmp_path / "m.gif") as gif:
        assert gif.n_frames == len(range(0, result.steps + 1, 5)) + (result.steps % 5 != 0)
    proc = run_cli("animate", str(tmp / "results.json"), "--out", str(tmp_path / "f.png"), "--step", "10")
    assert proc.returncode == 0, proc.stderr
    with Image.open(tmp_path / "f.png") as png:
        assert png.size[0] > 300


@pytest.mark.processes
@pytest.mark.parametrize(
    ("setup", "args", "message"),
    [
        ("none", ["--out", "x.gif"], "cannot read it"),
        ("text", ["--out", "x.gif"], "not a results.json"),
        ("json", ["--out", "x.gif"], "no vehicles"),
        ("results", ["--out", "x.jpg"], "name a .gif, .mp4"),
        ("results", ["--out", "x.gif", "--every", "0"], "--every"),
        ("results", ["--out", "x.png", "--step", "100000"], "--step 100000"),
        ("folder", ["--out", "x.gif"], "no metadata.yaml"),
    ],
)
def test_bad_input_is_named(tmp_path, lossy, setup, args, message):
    source = tmp_path / "src"
    if setup == "text":
        source.write_text("not json")
    elif setup == "json":
        source.write_text("{}")
    elif setup == "results":
        source.write_text((lossy[0] / "results.json").read_text())
    elif setup == "folder":
        source = tmp_path
    out_args = [a if not a.startswith("x.") else str(tmp_path / a) for a in args]
    proc = run_cli("animate", str(source), *out_args)
    assert proc.returncode == 2, proc.stdout
    assert message in proc.stderr and "Traceback" not in proc.stderr


def documented_topics() -> set[str]:
    rows = re.findall(r"^\| `(/[^`]+)`", (REPO / "docs" / "ros.md").read_text(), re.M)
    return set(rows)


def as_documented(topic: str) -> str:
    return re.sub(r"^/uav\d+/", "/uavN/", topic)


def test_the_viewer_configurations_show_documented_topics():
    documented = documented_topics()
    layout = json.loads((REPO / "docs" / "viewers" / "uav_coop.foxglove.json").read_text())
    named = set(layout["configById"]["3D!mission"]["topics"])
    for config in layout["configById"].values():
        for key in ("topicPath", "topicToRender"):
            if key in config:
                named.add(config[key])
        for path in config.get("paths", []):
            named.add(path["value"].split("{")[0].split(".")[0])
    assert {"/uav0/belief", "/world/markers", "/uav0/plan", "/uav0/teammate_markers"} <= named
    assert {as_documented(t) for t in named} <= documented
    rviz = yaml.safe_load((REPO / "docs" / "viewers" / "uav_coop.rviz").read_text())
    displays = rviz["Visualization Manager"]["Displays"]
    topics = {d["Topic"]["Value"] for d in displays}
    assert {as_documented(t) for t in topics} <= documented
    assert rviz["Visualization Manager"]["Global Options"]["Fixed Frame"] == "map"
    for d in displays:  # latched topics are asked for latched, the others volatile
        latched = as_documented(d["Topic"]["Value"]) not in {"/uavN/pose"}
        assert (d["Topic"]["Durability Policy"] == "Transient Local") == latched
