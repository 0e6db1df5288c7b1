"""A corpus of malformed scenario files and options: each is refused with exit 2, a message
that names the file (or option) and one line per problem, never a traceback, and nothing is
written. The scenario files are in tests/data/malformed/."""

from __future__ import annotations

from pathlib import Path

import pytest

from uav_coop.cli import main

CORPUS = sorted((Path(__file__).resolve().parents[1] / "data" / "malformed").glob("*.yaml"))


def test_the_corpus_is_there():
    assert len(CORPUS) >= 20


@pytest.mark.parametrize("path", CORPUS, ids=lambda p: p.stem)
@pytest.mark.parametrize("command", ["check", "run"])
def test_every_malformed_scenario_exits_2_naming_its_problems(path, command, tmp_path, capsys):
    args = [command, str(path)] + (["--out", str(tmp_path / "out")] if command == "run" else [])
    assert main(args) == 2
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert lines[0] == f"uavcoop: invalid scenario {path}:" or lines[0].startswith(f"uavcoop: invalid scenario {path}")
    assert len(lines) >= 2 and all(line.startswith("  ") and line.strip() for line in lines[1:])  # one per problem
    assert "Traceback" not in captured.err and captured.out == ""
    assert not (tmp_path / "out").exists()


BAD_OPTIONS = [
    ["run", "default", "--seed", "1x"],
    ["run", "default", "--seed", "-1"],
    ["run", "default", "--planner", "nosuch"],
    ["run", "default", "--option", "colour=red"],
    ["run", "default", "--option", "noequals"],
    ["run", "default", "--teammates", "psychic"],
    ["run", "nosuch_scenario"],
    ["transit", "default"],
    ["montecarlo", "--configs", "0"],
    ["montecarlo", "--configs", "x"],
    ["montecarlo", "--levels", "a,b"],
    ["montecarlo", "--levels", ""],
    ["montecarlo", "--planners", "es,nosuch"],
    ["montecarlo", "--workers", "0"],
    ["montecarlo", "--workers", "-3"],
    ["montecarlo", "--min-separation", "nan"],
    ["montecarlo", "--ranges", "5,abc"],
    ["montecarlo", "--ranges", "nan"],
    ["montecarlo", "--losses", "1.5", "--ranges", "5"],
    ["montecarlo", "--burst", "inf", "--ranges", "5"],
    ["montecarlo", "--algorithms", "ppp,nope"],  # the alias of --planners
    ["report", "/no/such/results.json"],
    ["--plugin", "no_such_module_anywhere", "planners"],
]


@pytest.mark.parametrize("args", BAD_OPTIONS, ids=" ".join)
def test_every_bad_option_exits_2_with_one_line(args, tmp_path, capsys):
    out = ["--out", str(tmp_path / "out")] if args[0] in ("run", "transit", "montecarlo") else []
    with pytest.raises(SystemExit) as done:
        code = main([*args, *out])
        raise SystemExit(code)
    assert done.value.code == 2
    captured = capsys.readouterr()
    # One line says what is wrong (argparse prints its usage before it; a scenario's problems
    # follow it, indented).
    errors = [line for line in captured.err.splitlines() if line.startswith("uavcoop")]
    assert len(errors) == 1 and ("error" in errors[0] or "invalid scenario" in errors[0])
    assert "Traceback" not in captured.err
    assert not (tmp_path / "out").exists()
