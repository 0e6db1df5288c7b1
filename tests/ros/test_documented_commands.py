"""Every command the README (and the planner guide) marks runnable runs as written, from the
repository root, in order; and the ROS benchmarks answer --help without writing anything
and run at a tiny size.

A block is runnable when the line before its fence is ``<!-- runnable -->`` (a bash block:
each line is one command) or ``<!-- runnable: NAME.py -->`` (a Python block saved as NAME.py
on the path of the commands after it)."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import processes
import pytest

REPO = Path(__file__).resolve().parents[2]
BENCH = REPO / "tests" / "bench"
sys.path.insert(0, str(BENCH))
import tables  # noqa: E402

BLOCK = re.compile(r"<!-- runnable(?:: (?P<file>[\w.]+))? -->\n```(?P<lang>\w+)\n(?P<body>.*?)```", re.S)


def runnable_blocks(doc: Path) -> list[tuple[str | None, str, str]]:
    return [(m["file"], m["lang"], m["body"]) for m in BLOCK.finditer(doc.read_text())]


def test_the_readme_marks_its_commands_runnable_but_not_the_suite_itself():
    blocks = runnable_blocks(REPO / "README.md")
    commands = "\n".join(body for _, lang, body in blocks if lang == "bash")
    assert "ros2_ws/run_mission.sh" in commands
    assert "ros2_ws/test.sh" not in commands  # it is this very suite
    assert len(blocks) >= 2


@pytest.mark.processes
@pytest.mark.slow
@pytest.mark.parametrize("doc", ["README.md", "docs/planners.md"])
def test_every_runnable_command_runs_as_written(doc, tmp_path):
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(tmp_path), os.environ.get("PYTHONPATH", "")])}
    ran = 0
    for name, lang, body in runnable_blocks(REPO / doc):
        if name is not None:
            (tmp_path / name).write_text(body)
            continue
        assert lang == "bash", f"{doc}: a runnable {lang} block needs a file name"
        for line in body.splitlines():
            command = line.split("  #", 1)[0].strip()
            if not command:
                continue
            proc = processes.run(["bash", "-c", command], cwd=REPO, env=env, timeout=500)
            assert proc.returncode == 0, f"{doc}: `{command}` exited {proc.returncode}:\n{proc.stderr[-3000:]}"
            ran += 1
    assert ran > 0


ROS_BENCHES = [
    "ros/bench_lockstep.py",
    "ros/bench_transit_lockstep.py",
    "ros/bench_mission.py",
    "ros/bench_recording.py",
    "ros/bench_layouts.py",
    "ros/bench_relay.py",
    "ros/bench_flood.py",
    "ros/bench_distribution.py",
]


def bench(script: str, *args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    # Within pytest's own timeout, so that a stuck run is stopped whole and fails showing
    # what it printed (processes.run).
    return processes.run([sys.executable, BENCH / script, *args], cwd=cwd, timeout=420)


@pytest.mark.processes
@pytest.mark.parametrize("script", ROS_BENCHES)
def test_ros_bench_help_prints_and_writes_nothing(script, tmp_path):
    before = {p: p.stat().st_mtime for p in tables.RESULTS.rglob("*")}
    proc = bench(script, "--help", cwd=tmp_path)
    assert proc.returncode == 0 and "--out" in proc.stdout, proc.stderr
    assert list(tmp_path.iterdir()) == []
    assert {p: p.stat().st_mtime for p in tables.RESULTS.rglob("*")} == before


@pytest.mark.processes
@pytest.mark.slow
@pytest.mark.parametrize(
    ("script", "args", "name"),
    [
        (
            "ros/bench_lockstep.py",
            ["--uavs", "2", "--repeats", "1", "--k-max", "8", "--floor-steps", "20", "--pings", "20"],
            "lockstep",
        ),
        ("ros/bench_mission.py", ["--scenario", "default"], "mission"),
        ("ros/bench_recording.py", ["--uavs", "1", "--repeats", "1", "--k-max", "8"], "recording"),
        (
            "ros/bench_layouts.py",
            [
                "--uavs",
                "2",
                "--rounds",
                "1",
                "--k-max",
                "8",
                "--floor-steps",
                "20",
                "--pings",
                "20",
                "--timeout",
                "120",
            ],
            "layouts",
        ),
        ("ros/bench_relay.py", ["--uavs", "2,3", "--rounds", "1", "--seconds", "0.01"], "relay"),
        ("ros/bench_flood.py", ["--rates", "0,2", "--k-max", "4"], "flood"),
        (
            "ros/bench_distribution.py",
            ["--teams", "2", "--repeats", "1", "--k-max", "8", "--floor-steps", "20", "--startup-scenarios", ""],
            "distribution",
        ),
    ],
)
def test_a_tiny_ros_bench_run_writes_its_results_only_with_out(script, args, name, tmp_path):
    out = tmp_path / "out"
    proc = bench(script, *args, "--out", str(out), cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr[-3000:]
    doc = json.loads((out / f"{name}.json").read_text())
    assert (out / f"{name}.md").read_text() == tables.render_bench(name, out)
    if name == "mission":
        assert doc["equals_core"] is True
        assert doc["bag"]["equals_in_process_recording"] is True
        assert (out / "mission" / "results.json").exists()
        assert (out / "mission" / "animation_frame.png").exists()
    if name == "distribution":  # the same mission in process and over ROS, its start-up timed
        (row,) = doc["rows"]
        assert row["ros"]["auto"]["same_outcome"] is True and row["ros"]["auto"]["all_uavs_flew"] is True
        assert row["ros"]["auto"]["startup_s"] > 0 and row["floor"]["steps_per_s"] > 0
    if name == "layouts":  # 2 UAVs in 2 processes, (as many as cores,) 1: the same mission in each
        processes = [r["processes"] for r in doc["layouts"]]
        assert processes[0] == 2 and processes[-1] == 1 and processes == sorted(set(processes), reverse=True)
        assert doc["outcomes_agree_across_layouts"] is True
        assert sum(r["auto"] for r in doc["layouts"]) == 1 and sum(r["fastest"] for r in doc["layouts"]) == 1
    if name == "flood":  # the control and a flood well within the readers' depth: both unchanged
        assert [r["unchanged"] for r in doc["rows"]] == [True, True] and doc["rows"][1]["forged_sent"] > 0
    if name == "recording":
        row = doc["missions"][0]
        assert row["bag_messages"] > 0 and row["bag_topics"] > 0
