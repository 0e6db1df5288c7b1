"""The CLI's printing, kept apart from its computing: the summary lines of a results
document, the paced timing line, and the argument types."""

from __future__ import annotations

import argparse
import time

import pytest

from uav_coop.cli import main
from uav_coop.cli.common import seed, workers
from uav_coop.cli.planners import planner_lines
from uav_coop.cli.report import mission_summary_lines, pace_line
from uav_coop.scenario import load_scenario
from uav_coop.sim.mission import Mission
from uav_coop.sim.runner import LocalTeam, Payload, fly, run_mission


def test_a_paced_run_reports_its_paced_wall_time_and_its_compute_only_rate():
    timing = {"wall_s": 0.5, "elapsed_s": 10.0, "steps": 100, "steps_per_s": 200.0}
    line = pace_line(timing)
    assert "wall 10.00 s for 100 steps, paced: 10.0 steps/s" in line
    assert "computing alone 0.50 s: 200.0 steps/s" in line
    plain = pace_line({**timing, "elapsed_s": 0.52})
    assert plain == "  wall 0.50 s for 100 steps: 200.0 steps/s"


def test_the_engine_counts_pauses_between_steps_in_elapsed_but_not_in_wall():
    mission: Mission[Payload] = Mission(load_scenario("default"), radio=False)
    team = LocalTeam(mission)
    fly(mission, team, max_steps=3)
    time.sleep(0.2)  # a pause between steps, as a paced driver makes
    fly(mission, team)
    timing = mission.result().timing
    assert timing["elapsed_s"] >= timing["wall_s"] + 0.19
    assert "paced" in pace_line(timing)


def test_the_summary_is_built_from_the_results_document_alone():
    doc = run_mission(load_scenario("default")).to_dict()
    lines = mission_summary_lines(doc, source="<builtin default>", targets=True)
    assert lines[0] == "scenario default (<builtin default>), planner MPPP, seed 0, teammates naive"
    assert f"  steps {doc['steps']} of k_max 625; targets found 3/3; credits 6/6" in lines
    assert sum(line.startswith("  target ") for line in lines) == 3
    assert any(line.startswith("  lower bounds: oracle makespan 14") for line in lines)
    assert any(line.startswith("  messages sent ") for line in lines)
    lost = {**doc, "targets": [{**t, "found_step": None} for t in doc["targets"]]}
    assert "targets found 0/3" in "\n".join(mission_summary_lines(lost))


@pytest.mark.parametrize("text", ["1x", "-1", "1.5", "1e3", "", " ", "٣"])
def test_seed_refuses_anything_but_decimal_digits(text):
    with pytest.raises(argparse.ArgumentTypeError):
        seed(text)


def test_seed_and_workers_take_plain_integers():
    assert seed("42") == 42 and seed("0") == 0
    assert workers("3") == 3
    with pytest.raises(argparse.ArgumentTypeError):
        workers("0")


def test_planners_are_listed_with_their_descriptions_through_the_public_api():
    lines = planner_lines()
    names = [line.split()[0] for line in lines]
    assert {"es", "ppp", "mppp"} <= set(names)
    assert all(len(line.split(maxsplit=1)) == 2 for line in lines)


def test_version(capsys):
    with pytest.raises(SystemExit) as done:
        main(["--version"])
    assert done.value.code == 0
    assert capsys.readouterr().out.startswith("uavcoop ")


@pytest.mark.parametrize(
    "args",
    [
        ["run", "default", "--seed", "1x"],
        ["montecarlo", "--workers", "0"],
        ["montecarlo", "--burst", "nan", "--ranges", "5"],
        ["montecarlo", "--level", "inf", "--ranges", "5"],
    ],
)
def test_bad_numbers_exit_2_before_any_work(args, tmp_path, capsys):
    with pytest.raises(SystemExit) as done:
        main([*args, "--out", str(tmp_path / "out")])
    assert done.value.code == 2
    assert "error:" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()
