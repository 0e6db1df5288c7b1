"""Sweeps on a Dask cluster and sweeps that resume: the same rows as one uninterrupted local
run, a journal that survives a kill, and clear refusals of a journal or scheduler that is
not this study's."""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest
from waiting import wait_for

from uav_coop.cli import main
from uav_coop.scenario import load_scenario
from uav_coop.studies import montecarlo as mc
from uav_coop.studies import sweep

SMALL = ["--configs", "3", "--levels", "0.5,3", "--planners", "es,mppp", "--seed", "5", "--no-plots", "--quiet"]


def runs(folder: Path, name: str = "runs.csv") -> list[dict[str, str]]:
    """The rows of a study, without its one timing column."""
    with (folder / name).open() as fh:
        return [{k: v for k, v in r.items() if k not in mc.TIMING_COLUMNS} for r in csv.DictReader(fh)]


@pytest.mark.processes
def test_a_sweep_on_a_dask_cluster_writes_the_rows_of_the_local_run(tmp_path):
    distributed = pytest.importorskip("distributed")
    assert main(["montecarlo", *SMALL, "--workers", "1", "--out", str(tmp_path / "local")]) == 0
    # Loopback only, no dashboard: the test opens no port beyond this machine.
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None
    ) as cluster:
        address = cluster.scheduler_address
        assert main(["montecarlo", *SMALL, "--scheduler", address, "--out", str(tmp_path / "dask")]) == 0
        sweep_args = [
            "--ranges",
            "8,inf",
            "--losses",
            "0,0.4",
            "--configs",
            "2",
            "--planners",
            "ppp",
            "--teammates",
            "olfo",
        ]
        sweep_args += ["--no-plots", "--quiet"]
        assert main(["montecarlo", *sweep_args, "--scheduler", address, "--out", str(tmp_path / "dask")]) == 0
    local = runs(tmp_path / "local")
    assert len(local) == 3 * 2 * 2
    assert runs(tmp_path / "dask") == local
    assert main(["montecarlo", *sweep_args, "--workers", "1", "--out", str(tmp_path / "local")]) == 0
    assert runs(tmp_path / "dask", "comms_runs.csv") == runs(tmp_path / "local", "comms_runs.csv")
    doc = json.loads((tmp_path / "dask" / "summary.json").read_text())
    assert doc["meta"]["scheduler"] == address and doc["meta"]["workers"] == 2
    assert not (tmp_path / "dask" / "runs.partial.jsonl").exists()  # complete: the journal is gone


@pytest.mark.processes
def test_a_killed_sweep_resumes_where_it_stopped_and_writes_the_uninterrupted_rows(tmp_path):
    study = ["montecarlo", "--configs", "16", "--levels", "3", "--planners", "es", "--seed", "2", "--no-plots"]
    assert main([*study, "--quiet", "--workers", "1", "--out", str(tmp_path / "whole")]) == 0
    out = tmp_path / "killed"
    journal = out / "runs.partial.jsonl"
    command = [sys.executable, "-m", "uav_coop.cli", *study, "--workers", "1", "--out", str(out)]
    proc = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    # Polled often: the kill must land while the sweep runs, soon after its second mission.
    wait_for(
        lambda: proc.poll() is not None or (journal.exists() and journal.read_text().count("\n") >= 3),
        120,
        "the journal's header and two missions",
        poll=0.005,
    )
    assert proc.poll() is None, "the sweep finished before it could be killed: make the study longer"
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait(timeout=30)
    kept = journal.read_text().count("\n") - 1
    assert 2 <= kept < 16 and not (out / "runs.csv").exists()
    resumed = subprocess.run(command, capture_output=True, text=True, timeout=300)
    assert resumed.returncode == 0, resumed.stderr
    assert f"resuming: {kept} missions already in" in resumed.stderr
    assert runs(out) == runs(tmp_path / "whole")
    assert not journal.exists()


def test_a_journal_of_other_settings_is_refused_and_left_as_it_is(tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    base = load_scenario("default")
    other = sweep.study_fingerprint(base, mc.MonteCarloConfig(n_configs=9), "montecarlo")
    text = json.dumps({"format": sweep.JOURNAL_FORMAT, "study": other, "label": "Monte Carlo"}) + "\n"
    (out / "runs.partial.jsonl").write_text(text)
    assert main(["montecarlo", *SMALL, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "runs.partial.jsonl: holds a partial Monte Carlo of different settings" in err
    assert (out / "runs.partial.jsonl").read_text() == text and not (out / "runs.csv").exists()
    (out / "runs.partial.jsonl").write_text("not a journal\n")
    assert main(["montecarlo", *SMALL, "--out", str(out)]) == 2
    assert "line 1 is not a uav_coop.sweep-journal/1 header" in capsys.readouterr().err


def test_the_journal_drops_a_cut_last_line_and_names_a_damaged_one(tmp_path):
    journal = sweep.Journal(tmp_path / "j.jsonl", "abc")
    journal.start()
    journal.append((0, 0.5), [{"steps": 3, "all_found": True, "level": 0.5}])
    journal.append((1, float("inf")), [{"steps": 4, "all_found": False, "level": 1.0}])
    assert journal.load() == {
        (0, 0.5): [{"steps": 3, "all_found": True, "level": 0.5}],
        (1, float("inf")): [{"steps": 4, "all_found": False, "level": 1.0}],
    }
    with journal.path.open("a") as fh:
        fh.write('{"task": [2, 0.5], "rows": [{"st')  # killed while writing
    assert set(journal.load()) == {(0, 0.5), (1, float("inf"))}
    journal.start()  # a resumed run keeps the header, and appends after the cut line...
    lines = journal.path.read_text().split("\n")
    lines[2] = "{damaged"
    journal.path.write_text("\n".join(lines))
    with pytest.raises(sweep.SweepError, match=r"j.jsonl: line 3 is damaged"):
        journal.load()


def _square_until_three(i: int, u: float) -> list[dict[str, float]]:
    if i == 3:
        raise KeyboardInterrupt  # Ctrl-C while the fourth task runs
    return [{"config": i, "value": i * i * u}]


def test_an_interrupted_sweep_keeps_what_finished_says_how_to_resume_and_resumes(tmp_path, capsys):
    journal = sweep.Journal(tmp_path / "j.jsonl", "abc")
    keys = [(i, 2.0) for i in range(6)]
    common = {"shared": (), "journal": journal, "progress": True, "workers": 1}
    with pytest.raises(KeyboardInterrupt):
        sweep.run_journaled(_square_until_three, keys, 1, **common)
    assert f"the finished missions are in {journal.path}; the same command resumes" in capsys.readouterr().err
    assert sorted(journal.load()) == keys[:3]
    ran: list[int] = []

    def square(i: int, u: float) -> list[dict[str, float]]:
        ran.append(i)
        return [{"config": i, "value": i * i * u}]

    rows = sweep.run_journaled(square, keys, 1, **common)
    assert ran == [3, 4, 5]  # the finished tasks are not run again
    assert "resuming: 3 missions already in" in capsys.readouterr().err
    assert sorted(rows, key=lambda r: r["config"]) == [{"config": i, "value": i * i * 2.0} for i in range(6)]


@pytest.mark.parametrize(
    ("address", "message"),
    [
        ("nonsense", "expected tcp://HOST:PORT with a port in 1-65535"),
        ("tcp://127.0.0.1:99999", "expected tcp://HOST:PORT with a port in 1-65535"),
        ("udp://127.0.0.1:8786", "got udp://"),
        ("tcp://127.0.0.1:1", "nothing answers there"),
    ],
)
def test_a_scheduler_address_that_cannot_be_used_is_named(tmp_path, capsys, address, message):
    assert main(["montecarlo", *SMALL, "--scheduler", address, "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert f"--scheduler {address}" in err and message in err
    assert "Traceback" not in err and not (tmp_path / "runs.partial.jsonl").exists()


def test_workers_and_scheduler_together_are_refused(tmp_path, capsys):
    assert (
        main(["montecarlo", *SMALL, "--workers", "2", "--scheduler", "tcp://127.0.0.1:1", "--out", str(tmp_path)]) == 2
    )
    assert "give --workers or --scheduler, not both" in capsys.readouterr().err


def test_the_fingerprint_follows_what_decides_the_rows_and_nothing_else():
    base = load_scenario("default")
    config = mc.MonteCarloConfig(n_configs=4, seed=1)
    again = sweep.study_fingerprint(load_scenario("default"), mc.MonteCarloConfig(n_configs=4, seed=1), "montecarlo")
    assert sweep.study_fingerprint(base, config, "montecarlo") == again
    assert sweep.study_fingerprint(base, mc.MonteCarloConfig(n_configs=4, seed=2), "montecarlo") != again
    assert sweep.study_fingerprint(load_scenario("lossy"), config, "montecarlo") != again
    assert sweep.study_fingerprint(base, config, "comms") != again
