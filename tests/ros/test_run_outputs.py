"""run_mission.sh's outputs: two missions cannot share an --out, a failed rerun leaves the
previous results as they were, and a stopped mission leaves what it had, flagged partial."""

from __future__ import annotations

import json
import re
import subprocess
from pathlib import Path

import processes
import pytest
from status_watch import StatusWatch
from waiting import wait_for

pytestmark = pytest.mark.processes  # every test here starts processes (tests/conftest.py: tiers)

WS = Path(__file__).resolve().parents[2] / "ros2_ws"


#: Names run_mission.sh writes (or wrote) in --out: a link planted at any of them must not
#: be written through (the victim keeps its bytes).
PLANTED = [".lock", "results.json", "trajectories.png", "transit.png", "logs", "partial"]


@pytest.mark.slow
def test_a_second_mission_into_the_same_out_is_refused_and_the_first_completes(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    victim = tmp_path / "victim"
    victim.mkdir()
    (victim / "keep").write_text("keep me\n")
    for name in PLANTED:  # an outsider's links, planted before the mission
        (out / name).symlink_to(victim if name in ("logs", "partial") else victim / "keep")
    first = subprocess.Popen(
        [str(WS / "run_mission.sh"), "--scenario", "default", "--out", str(out), "--pace", "0.05"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    wait_for(lambda: list(out.glob(".run.*")), 60, "the first mission's run folder")
    second = processes.run(
        [str(WS / "run_mission.sh"), "--scenario", "lossy", "--out", str(out)],
        timeout=60,
    )
    assert second.returncode == 2
    assert f"another mission is writing into {out}" in second.stderr
    assert first.wait(timeout=300) == 0, first.stderr
    doc = json.loads((out / "results.json").read_text())
    assert doc["scenario"] == "default" and doc["all_found"]
    assert not list(out.glob(".run.*"))  # the run folder was emptied into out
    assert sorted(p.name for p in victim.iterdir()) == ["keep"] and (victim / "keep").read_text() == "keep me\n"
    assert not (out / "results.json").is_symlink() and (out / "logs" / "world.log").is_file()


@pytest.mark.slow
def test_a_failed_rerun_leaves_the_previous_results(tmp_path):
    out = tmp_path / "out"
    ok = processes.run(
        [str(WS / "run_mission.sh"), "--scenario", "default", "--out", str(out)],
        timeout=300,
    )
    assert ok.returncode == 0, ok.stderr
    before = (out / "results.json").read_text()
    # The world cannot start this one: a deadline too short for any UAV to connect fails the
    # mission after the nodes started (the scripts' own checks run before any node).
    failed = processes.run(
        [str(WS / "run_mission.sh"), "--scenario", "default", "--out", str(out), "--timeout", "0.5"],
        timeout=300,
    )
    assert failed.returncode != 0
    assert "the previous results in" in failed.stderr
    assert (out / "results.json").read_text() == before


@pytest.mark.slow
@pytest.mark.parametrize("how", ["timeout", "sigterm"])
def test_a_stopped_mission_leaves_what_it_had_flagged_partial_beside_the_previous_results(tmp_path, how):
    out = tmp_path / "out"
    out.mkdir()
    previous = '{"earlier": "complete results"}\n'
    (out / "results.json").write_text(previous)
    # Paced: 95 steps of at least 0.4 s, still running when it is stopped.
    cmd = [str(WS / "run_mission.sh"), "--scenario", "default", "--out", str(out), "--pace", "0.4"]
    if how == "timeout":
        stopped = processes.run([*cmd, "--timeout", "20"], timeout=300)
        assert stopped.returncode == 1
        stderr = stopped.stderr
    else:
        proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        head = []
        for line in proc.stderr:  # up to the line naming the mission's domain
            head.append(line)
            if line.startswith("run_mission.sh: domain "):
                break
        domain = int(re.search(r"run_mission.sh: domain (\d+),", head[-1]).group(1))
        with StatusWatch(domain) as watch:
            watch.wait_for_step(3, 120)  # some steps flown
        proc.terminate()
        _, rest = proc.communicate(timeout=120)
        stderr = "".join(head) + rest
        assert proc.returncode == 130
    assert "what it had is in" in stderr, stderr
    assert (out / "results.json").read_text() == previous  # never over a complete result
    doc = json.loads((out / "partial" / "results.json").read_text())
    partial = doc["partial"]
    assert partial["phase"] == "search" and 0 < partial["step"] < doc["k_max"]
    assert doc["steps"] == partial["step"]
    assert all(t["found_step"] is None or t["found_step"] <= partial["step"] for t in doc["targets"])
    # What it had is the mission so far: one trajectory point per flown step (and the start).
    assert all(len(v["trajectory"]) == partial["step"] + 1 for v in doc["vehicles"])
    assert (out / "partial" / "logs" / "world.log").is_file()
    assert not list(out.glob(".run.*"))
    report = processes.run(
        [str(WS / "uavcoop.sh"), "report", str(out / "partial" / "results.json")],
        timeout=120,
    )
    assert "PARTIAL: the mission was stopped" in report.stdout, report.stdout + report.stderr
