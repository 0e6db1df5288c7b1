"""The Monte Carlo study: placement, determinism across worker counts, outputs."""

import csv
import json
import math

import pytest

from uav_coop.scenario import load_scenario
from uav_coop.studies import montecarlo as mc


def test_targets_sit_u_widths_from_their_random_peak_centres():
    base = load_scenario("default")
    config = mc.MonteCarloConfig(seed=3)
    for index in range(5):
        for level in (0.5, 2.0, 3.0):
            s = mc.configuration_scenario(base, config, index, level)
            centres = [p.centre for p in s.public.peaks]
            for a in range(len(centres)):
                for b in range(a + 1, len(centres)):
                    assert math.dist(centres[a], centres[b]) >= config.min_separation
            for t in s.truth.targets:
                r = math.dist(t.cell, s.public.peaks[t.peak].centre)
                assert abs(r - level * 4) <= math.sqrt(2) / 2 + 1e-9
                assert 0 <= t.cell[0] < 50 and 0 <= t.cell[1] < 50


@pytest.mark.processes
def test_study_is_the_same_with_one_or_two_workers_and_writes_its_outputs(tmp_path):
    base = load_scenario("default")
    config = mc.MonteCarloConfig(n_configs=2, levels=(0.5, 1.0), seed=11)
    one = mc.run_montecarlo(base, config, workers=1, progress=False)
    two = mc.run_montecarlo(base, config, workers=2, progress=False)
    strip = [{k: v for k, v in r.items() if k not in mc.TIMING_COLUMNS} for r in one]
    assert strip == [{k: v for k, v in r.items() if k not in mc.TIMING_COLUMNS} for r in two]
    assert len(one) == 2 * 2 * 3
    summary = mc.summarise(one, seed=config.seed)
    assert summary == mc.summarise(two, seed=config.seed)  # the bootstrap is seeded too
    meta = mc.config_meta(base, config, 1, 1.0, len(one), one)
    written = mc.write_outputs(tmp_path, one, summary, meta)
    names = {p.name for p in written}
    assert {"runs.csv", "summary.json", "summary.md", "figure6.png", "steps.png", "detection.png"} <= names
    assert "kaplan_meier.png" in names
    rows = list(csv.DictReader((tmp_path / "runs.csv").open()))
    assert len(rows) == 12 and {"steps", "oracle_makespan", "coverage_bound"} <= set(rows[0])
    assert {r["format"] for r in rows} == {mc.RUNS_FORMAT}
    doc = json.loads((tmp_path / "summary.json").read_text())
    assert doc["format"] == mc.SUMMARY_FORMAT
    assert {s["planner"] for s in doc["summary"]} == {"es", "ppp", "mppp"}
    for s in doc["summary"]:
        lo, hi = s["detection_ci95"]
        assert 0.0 <= lo <= s["detection_probability"] <= hi <= 1.0
        lo, hi = s["mean_steps_ci95"]
        assert lo <= s["mean_steps"] + 1e-9 and s["mean_steps"] - 1e-9 <= hi
    # every pair of planners at every level, on the two shared configurations
    pairs = {(c["level"], c["a"], c["b"]) for c in doc["meta"]["paired"]}
    assert pairs == {(u, a, b) for u in (0.5, 1.0) for a, b in (("es", "ppp"), ("es", "mppp"), ("ppp", "mppp"))}
    assert all(c["n"] == 2 and 0.0 <= c["wilcoxon_p"] <= 1.0 for c in doc["meta"]["paired"])
    table = (tmp_path / "summary.md").read_text()
    assert "detection 95 %" in table and "Wilcoxon p" in table and "McNemar p" in table
    for s in doc["summary"]:
        assert s["max_credits"] == 2 * 6
        assert s["found_runs_below_oracle"] == 0
    assert "| MPPP | 0.5 |" in (tmp_path / "summary.md").read_text()


def test_the_high_uncertainty_panel_never_plots_low_levels(tmp_path):
    """A study with levels only up to 1.5v has no high-uncertainty data: that panel is left
    empty (and says so), where it used to fall back to plotting the low levels again."""
    from uav_coop.studies.plots import figure6, split_levels

    assert split_levels([0.5, 2.0, 1.5, 3.0]) == ([0.5, 1.5], [2.0, 3.0])
    assert split_levels([0.5, 1.0]) == ([0.5, 1.0], [])
    assert split_levels([2.5]) == ([], [2.5])
    row = {
        "credits": 6,
        "max_credits": 6,
        "detection_probability": 1.0,
        "mean_steps": 40.0,
        "mean_oracle_makespan": 20.0,
        "mean_coverage_bound": 10.0,
    }
    summary = [{"planner": "mppp", "level": u, **row} for u in (0.5, 1.0)]
    written = figure6(summary, tmp_path)
    assert {p.name for p in written} >= {"credits_low.png", "credits_high.png", "figure6.png"}
    assert all(p.stat().st_size > 0 for p in written)


def test_every_planner_a_plot_draws_gets_its_own_colour_and_marker():
    """The built-ins keep their styles; other planners (a user's) never take one of theirs
    or each other's, so that no two lines of a Figure 6 panel look alike."""
    from uav_coop.studies.plots import _style

    names = ["es", "ppp", "mppp", "horizon", "greedy", "mine", "yours"]
    styles = [_style(n, names) for n in names]
    assert len(set(styles)) == len(names)
    assert len({colour for colour, _ in styles}) == len(names)
    assert _style("greedy", names) == _style("greedy", ["greedy", "mppp"])  # first of the others


def test_the_committed_study_says_what_the_docs_say_it_says():
    """Each comparative sentence of docs/seed001.md and the README's planner section, checked
    on the committed 200-configuration study (tests/bench/results/montecarlo/summary.json)."""
    import json
    from pathlib import Path

    doc = json.loads(
        (Path(__file__).resolve().parents[1] / "bench" / "results" / "montecarlo" / "summary.json").read_text()
    )
    rows = {(r["planner"], r["level"]): r for r in doc["summary"]}
    pair = {(c["a"], c["b"], c["level"]): c for c in doc["meta"]["paired"]}
    levels = doc["meta"]["levels"]
    assert doc["meta"]["n_configs"] == 200 and doc["meta"]["planners"] == ["es", "ppp", "mppp", "horizon"]

    def faster(a, b, level, p=0.001):  # a needs fewer steps than b, significantly
        c = pair.get((b, a, level))
        diff = c["mean_step_difference"] if c else -pair[(a, b, level)]["mean_step_difference"]
        chance = c["wilcoxon_p"] if c else pair[(a, b, level)]["wilcoxon_p"]
        return diff > 0 and chance < p

    for level in (0.5, 1.0):  # PPP and MPPP find every target and beat ES; MPPP beats PPP
        assert rows[("ppp", level)]["detection_probability"] == rows[("mppp", level)]["detection_probability"] == 1
        assert faster("ppp", "es", level) and faster("mppp", "es", level) and faster("mppp", "ppp", level)
    for name in ("ppp", "mppp"):  # their detection falls as the error grows
        detection = [rows[(name, u)]["detection_probability"] for u in levels]
        assert detection == sorted(detection, reverse=True) and detection[-1] < 0.5
    for level in (2.0, 2.5, 3.0):  # from 2v on, exhaustive search beats both
        assert faster("es", "ppp", level) and faster("es", "mppp", level)
    for level in levels:  # horizon finds every target and beats all three, everywhere
        assert rows[("horizon", level)]["detection_probability"] == 1
        assert all(faster("horizon", other, level) for other in ("es", "ppp", "mppp"))
