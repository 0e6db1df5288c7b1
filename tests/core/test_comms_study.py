"""The communication sweep of `uavcoop montecarlo --ranges/--losses`."""

import json
import math
import subprocess
import sys

import pytest

from uav_coop.scenario import load_scenario
from uav_coop.studies import comms_study as cs


def test_link_spec_reaches_the_requested_mean_loss_and_burst():
    spec = cs.link_spec(15.0, 0.5, 5.0).gilbert_elliott
    assert spec.mean_loss == pytest.approx(0.5) and 1 / spec.p_bad_to_good == pytest.approx(5.0)
    assert cs.link_spec(math.inf, 0.0, 5.0).perfect
    with pytest.raises(ValueError, match="--losses: each must be in"):
        cs.CommsStudyConfig(losses=(1.0,))
    with pytest.raises(ValueError, match="--teammates: unknown psychic"):
        cs.CommsStudyConfig(policies=("psychic",))


@pytest.mark.processes
def test_sweep_rows_reflect_their_links():
    config = cs.CommsStudyConfig(
        n_configs=2, ranges=(8.0, math.inf), losses=(0.0, 0.5), planners=("mppp",), policies=("naive",)
    )
    rows = cs.run_comms_study(load_scenario("default"), config, workers=1, progress=False)
    assert len(rows) == 2 * 2 * 2
    summary = {(s["range"], s["loss"]): s for s in cs.summarise(rows)}
    perfect = summary[(math.inf, 0.0)]
    assert perfect["delivered_per_step"] == perfect["sent_per_step"] == 12.0  # 4 UAVs x 3 teammates
    assert perfect["knowledge_gap_mean"] == 0.0
    for key in ((8.0, 0.0), (math.inf, 0.5), (8.0, 0.5)):
        assert summary[key]["delivered_per_step"] < summary[key]["sent_per_step"]
        assert summary[key]["knowledge_gap_mean"] > 0.0
    assert summary[(8.0, 0.5)]["delivered_per_step"] < summary[(8.0, 0.0)]["delivered_per_step"]
    again = cs.run_comms_study(load_scenario("default"), config, workers=2, progress=False)
    assert again == rows  # the same whatever the number of workers


@pytest.mark.processes
def test_cli_sweep_writes_its_outputs_and_refuses_bad_levels(tmp_path):
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "uav_coop.cli",
            "montecarlo",
            "--configs",
            "1",
            "--ranges",
            "10,inf",
            "--losses",
            "0",
            "--planners",
            "mppp",
            "--teammates",
            "naive",
            "--out",
            str(tmp_path),
            "--quiet",
            "--no-plots",
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr

    def no_constants(name):
        raise AssertionError(f"comms_summary.json is not strict JSON: {name}")

    doc = json.loads((tmp_path / "comms_summary.json").read_text(), parse_constant=no_constants)
    assert [s["range"] for s in doc["summary"]] == [10.0, None]  # null: unlimited, as in scenario files
    assert doc["meta"]["ranges"] == [10.0, None]
    assert "| MPPP | naive | 0 % | ∞ |" in (tmp_path / "comms_summary.md").read_text()
    bad = subprocess.run(
        [sys.executable, "-m", "uav_coop.cli", "montecarlo", "--losses", "0,1.5", "--out", str(tmp_path / "x")],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert bad.returncode == 2 and "--losses: each must be in [0, 1)" in bad.stderr
    assert not (tmp_path / "x").exists()
    for args, message in (
        (["--configs", "0", "--losses", "0"], "--configs: must be at least 1, got 0"),
        (["--workers", "-1", "--losses", "0"], "--workers: must be at least 1, got -1"),
        (["--level", "-1", "--losses", "0"], "--level: must be a non-negative number of peak widths, got -1.0"),
    ):
        proc = subprocess.run(
            [sys.executable, "-m", "uav_coop.cli", "montecarlo", *args, "--out", str(tmp_path / "y")],
            capture_output=True,
            text=True,
            timeout=60,
        )
        assert proc.returncode == 2 and message in proc.stderr and "Traceback" not in proc.stderr, proc.stderr
    assert not (tmp_path / "y").exists()


def test_every_line_of_the_sweep_plot_has_its_own_style_and_the_unlimited_range_is_labelled():
    keys = [(p, pol, loss) for p in ("ppp", "mppp") for pol in ("naive", "olfo") for loss in (0.0, 0.5)]
    styles = cs.plot_styles(keys)
    assert len({tuple(sorted(v.items())) for v in styles.values()}) == len(keys)  # no two alike
    assert {styles[("ppp", "olfo", 0.0)]["linestyle"], styles[("ppp", "naive", 0.0)]["linestyle"]} == {"-", "--"}
    assert styles[("ppp", "olfo", 0.5)]["marker"] != styles[("mppp", "olfo", 0.5)]["marker"]
    where, ticks, labels = cs.range_axis([8.0, math.inf, 15.0, 8.0])
    assert where > 15.0 and ticks == [8.0, 15.0, where] and labels == ["8", "15", "∞"]
    where, ticks, labels = cs.range_axis([8.0, 15.0])
    assert math.isnan(where) and labels == ["8", "15"]
