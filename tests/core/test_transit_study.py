"""The transit study's sweep and its summary (the README table's source)."""

import math

import pytest

from uav_coop.studies.transit_study import TransitStudyConfig, run_study, summarise, summary_markdown


@pytest.mark.processes
def test_the_study_flies_every_configuration_and_the_station_rows_report_the_adoption_delay():
    config = TransitStudyConfig(ranges=(math.inf,), losses=(0.0, 0.5), policies=("olfo",), seeds=2)
    rows = run_study(config, workers=1)
    assert len(rows) == 2 * (1 + 2)  # without and with a station; loss-free once, lossy per seed
    summary = {(s["station"], s["loss"]): s for s in summarise(rows)}
    assert set(summary) == {(False, 0.0), (False, 0.5), (True, 0.0), (True, 0.5)}
    assert summary[(True, 0.5)]["runs"] == 2 and summary[(False, 0.0)]["runs"] == 1
    assert all(s["turn_violations"] == 0 for s in summary.values())
    assert summary[(False, 0.0)]["adoption_delay_mean"] is None  # global news: nothing travels
    # a loss-free station: the plan reaches every UAV in the packet right after the replan
    assert summary[(True, 0.0)]["adoption_delay_mean"] == 1.0
    assert summary[(True, 0.5)]["adoption_delay_mean"] >= 1.0
    table = summary_markdown(summarise(rows))
    assert table.count("| station |") == 2 and table.count("| global |") == 2
