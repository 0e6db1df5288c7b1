"""The uavcoop command as a user runs it: clear errors with status 2, files on success."""

import json
import subprocess
import sys

import pytest

from uav_coop.cli import main


def run_cli(*args):
    return subprocess.run([sys.executable, "-m", "uav_coop.cli", *args], capture_output=True, text=True, timeout=300)


@pytest.mark.processes
def test_malformed_scenario_exits_2_naming_the_field_without_traceback(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text(
        "grid: {width: 50, height: 50}\nvehicles: [{start: [51, 3]}]\n"
        "prior: {peaks: [{centre: [6, 46], height: 3}]}\ntargets: [{cell: [7, 46]}]\n"
    )
    proc = run_cli("run", str(bad), "--out", str(tmp_path / "out"))
    assert proc.returncode == 2
    assert "vehicles[0].start: (51, 3) is outside the 50x50 grid" in proc.stderr
    assert "Traceback" not in proc.stderr
    assert not (tmp_path / "out").exists()  # nothing written


@pytest.mark.processes
def test_run_default_writes_results_and_plot(tmp_path):
    proc = run_cli("run", "default", "--out", str(tmp_path))
    assert proc.returncode == 0, proc.stderr
    doc = json.loads((tmp_path / "results.json").read_text())
    assert doc["all_found"] and doc["planner"] == "mppp"
    assert (tmp_path / "trajectories.png").stat().st_size > 10_000
    assert "oracle makespan" in proc.stdout


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["run", "default", "--planner", "astar"], "--planner: unknown planner 'astar'"),
        (["run", "default", "--option", "assignment=sideways"], "assignment must be 'fixed' or 'nearest'"),
        (["run", "default", "--option", "noequals"], "--option: expected KEY=VALUE"),
        (["run", "default", "--option", "depth=3"], "planner 'mppp': unknown option 'depth' (valid: assignment)"),
        (
            ["run", "default", "--planner", "es", "--option", "assignment=fixed"],
            "unknown option 'assignment' (valid: none)",
        ),
        (["run", "no/such/file.yaml"], "file not found"),
        (["montecarlo", "--levels", "1,x"], "--levels: expected comma-separated numbers"),
        (["montecarlo", "--planners", "es,zz"], "--planners: unknown zz"),
        (["montecarlo", "--algorithms", "es,zz"], "--planners: unknown zz"),  # the issue tracker's spelling
        (["montecarlo", "--configs", "0"], "--configs: must be at least 1"),
        (
            ["montecarlo", "--planners", "ppp,horizon", "--option", "mppp.assignment=fixed"],
            "--option mppp.assignment=fixed: 'mppp' is not one of this study's planners (ppp, horizon)",
        ),
        (
            ["montecarlo", "--planners", "ppp,horizon", "--option", "assignment=fixed"],
            "planner 'horizon': unknown option 'assignment' (valid: horizon, epsilon,",
        ),
        (["--plugin", "no_such_module_xyz", "planners"], "--plugin no_such_module_xyz: cannot import it"),
    ],
)
def test_user_mistakes_exit_2_with_a_message(args, message, capsys, tmp_path):
    assert main([*args, "--out", str(tmp_path)] if args[0] in ("run", "montecarlo") else args) == 2
    err = capsys.readouterr().err
    assert message in err
    assert "Traceback" not in err


@pytest.mark.processes
def test_montecarlo_options_can_go_to_one_planner(tmp_path):
    """PLANNER.KEY=VALUE reaches that planner only; KEY=VALUE every planner but ES."""
    args = ["montecarlo", "--configs", "1", "--levels", "0.5", "--planners", "es,ppp,horizon", "--quiet"]
    opts = ["--option", "ppp.assignment=fixed", "--option", "horizon.horizon=2", "--no-plots"]
    assert main([*args, *opts, "--out", str(tmp_path)]) == 0
    meta = json.loads((tmp_path / "summary.json").read_text())["meta"]
    assert meta["planner_options"] == {"ppp": {"assignment": "fixed"}, "horizon": {"horizon": 2}}


@pytest.mark.processes
def test_help_explains_every_montecarlo_option():
    proc = run_cli("montecarlo", "--help")
    assert proc.returncode == 0
    for option in ("--configs", "--levels", "--planners", "--seed", "--min-separation", "--workers", "--out"):
        assert option in proc.stdout


def test_check_describes_the_ground_station_and_answers_whether_there_is_one(capsys):
    assert main(["check", "relay"]) == 0
    out = capsys.readouterr().out
    assert "ground station at (25, 25) with links range 36 cells, Gilbert–Elliott loss 50 %" in out
    assert main(["check", "relay", "--ground"]) == 0 and capsys.readouterr().out == "yes\n"
    assert main(["check", "default", "--ground"]) == 0 and capsys.readouterr().out == "no\n"
    assert main(["check", "default"]) == 0 and "ground station" not in capsys.readouterr().out


@pytest.mark.processes
def test_transit_command_writes_its_outputs_and_refuses_a_search_only_scenario(tmp_path):
    proc = run_cli("transit", "transit", "--out", str(tmp_path))
    assert proc.returncode == 0, proc.stderr
    doc = json.loads((tmp_path / "transit.json").read_text())
    assert doc["format"] == "uav_coop.transit/1" and doc["turn_violations"] == 0 and all(doc["arrived"])
    assert (tmp_path / "transit.png").stat().st_size > 0
    assert "turn-limit violations 0" in proc.stdout and "avoided: yes" in proc.stdout
    bad = run_cli("transit", "default", "--out", str(tmp_path / "x"))
    assert bad.returncode == 2 and "has no transit: section" in bad.stderr and "Traceback" not in bad.stderr
    assert not (tmp_path / "x").exists()


@pytest.mark.processes
@pytest.mark.parametrize(
    "args",
    [
        ("run", "lossy", "--seed", "-1"),
        ("transit", "transit", "--seed", "-3"),
        ("montecarlo", "--configs", "1", "--seed", "x"),
    ],
)
def test_a_negative_or_malformed_seed_is_refused_by_name(tmp_path, args):
    proc = run_cli(*args, "--out", str(tmp_path / "out"))
    assert proc.returncode == 2 and "--seed: must be a non-negative integer" in proc.stderr
    assert "Traceback" not in proc.stderr and not (tmp_path / "out").exists()


def test_run_on_an_ingress_flies_the_transit_first_and_check_names_it(tmp_path, capsys):
    import json

    from uav_coop.cli import main

    assert main(["check", "ingress"]) == 0
    assert "transit first (ingress then search)" in capsys.readouterr().out
    assert main(["check", "transit", "--ground-node"]) == 0  # no station, but its reference paths
    assert capsys.readouterr().out.strip() == "yes"
    assert main(["check", "default", "--ground-node"]) == 0
    assert capsys.readouterr().out.strip() == "no"
    assert main(["run", "ingress", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert out.index("transit:") < out.index("steps 1") and "avoided: yes" in out
    doc = json.loads((tmp_path / "results.json").read_text())
    assert doc["transit"]["turn_violations"] == 0 and doc["all_found"]
    assert (tmp_path / "transit.png").exists() and (tmp_path / "trajectories.png").exists()
    assert main(["report", str(tmp_path / "results.json"), "--scenario", "ingress", "--out", str(tmp_path / "r")]) == 0
    assert (tmp_path / "r" / "transit.png").exists()


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--min-separation", "-5"], "argument --min-separation: must be at least 0, got '-5'"),
        (["--min-separation", "inf"], "argument --min-separation: must be a finite number"),
    ],
)
def test_montecarlo_numbers_out_of_range_are_refused_by_name(args, message, capsys, tmp_path):
    with pytest.raises(SystemExit) as exc:
        main(["montecarlo", *args, "--out", str(tmp_path / "out")])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err
    assert not (tmp_path / "out").exists()  # refused before any work
