"""Named families of missions and the seed sets kept apart (uav_coop.studies.families), and
``uavcoop montecarlo --family``."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

from uav_coop.cli import main
from uav_coop.search.planners import es_horizon
from uav_coop.studies import families as fam
from uav_coop.studies import montecarlo as mc

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "bench" / "core"))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "bench"))
import bench_families


@pytest.mark.parametrize("family", list(fam.FAMILIES.values()), ids=list(fam.FAMILIES))
def test_every_family_is_a_valid_scenario_with_its_grid_team_and_links(family):
    scenario = fam.family_scenario(family)
    pub = scenario.public
    assert (pub.width, pub.height, len(pub.vehicles), len(pub.peaks)) == (
        family.width,
        family.height,
        family.vehicles,
        family.targets,
    )
    assert pub.k_max == round(family.k_max_factor * es_horizon(family.width, family.height, family.vehicles))
    assert {p.width for p in pub.peaks} == {family.peak_width}
    assert scenario.comms.perfect == (family.comms == "perfect")
    starts = [v.start for v in pub.vehicles]
    if family.starts == "shared":
        assert max(max(x, y) for x, y in starts) <= 2  # side by side in one corner
    else:
        assert all(x in (0, family.width - 1) or y in (0, family.height - 1) for x, y in starts)  # on the border
    # Its peaks can be placed, at every level, in its first configurations.
    config = mc.MonteCarloConfig(n_configs=2, levels=fam.FAMILY_LEVELS, seed=0, min_separation=family.min_separation)
    for level in fam.FAMILY_LEVELS:
        mc.configuration_scenario(scenario, config, 1, level)


def test_the_families_span_what_the_study_claims():
    families = list(fam.FAMILIES.values())
    sides = [s for f in families for s in (f.width, f.height)]
    assert min(sides) <= 20 and max(sides) >= 100
    assert any(f.width != f.height for f in families)
    assert {f.vehicles for f in families} >= {1, 2, 4, 6, 8}
    assert {f.targets for f in families} >= {1, 2, 3, 4, 6}
    assert len({f.peak_width for f in families}) >= 3
    assert {f.starts for f in families} == {"spread", "shared"}
    assert {f.comms for f in families} == {"perfect", "lossy"}
    assert any(f.k_max_factor > 1 for f in families)  # one with steps to spare


def test_tuning_and_test_seeds_draw_different_configurations():
    assert fam.SEED_SETS["tune"] != fam.SEED_SETS["test"]
    base = fam.family_scenario(fam.FAMILIES["paper"])
    draws = {}
    for name, seed in fam.SEED_SETS.items():
        config = mc.MonteCarloConfig(n_configs=3, seed=seed)
        draws[name] = [mc.peak_centres(base.public, config, i) for i in range(3)]
    assert all(a != b for a, b in zip(draws["tune"], draws["test"], strict=True))


@pytest.mark.parametrize(
    ("text", "message"),
    [("nope", "unknown nope"), ("", "(none given)"), ("paper,nope", "unknown nope")],
)
def test_an_unknown_family_is_named_with_the_ones_there_are(text, message):
    with pytest.raises(ValueError) as err:
        fam.parse_families(text)
    assert message in str(err.value) and "paper" in str(err.value)


def test_all_and_repeated_names():
    assert fam.parse_families("all") == tuple(fam.FAMILIES.values())
    assert fam.parse_families("solo, solo ,pair") == (fam.FAMILIES["solo"], fam.FAMILIES["pair"])


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--family", "nope"], "unknown nope"),
        (["--family", "solo", "--scenario", "default"], "--scenario does not apply"),
        (["--family", "solo", "--ranges", "5"], "--ranges/--losses does not apply"),
        (["--family", "solo", "--transport", "ros"], "runs in process"),
        (["--seed-set", "tune"], "--seed-set chooses the seeds of a --family study"),
        (["--family", "solo", "--planners", "es,bogus"], "unknown bogus"),
        (["--family", "solo", "--levels", ""], "--levels"),
        (["--family", "solo", "--configs", "0"], "--configs: must be at least 1"),
        (["--family", "solo", "--planners", ""], "(none given)"),
    ],
)
def test_family_study_mistakes_exit_2_naming_them(args, message, capsys, tmp_path):
    assert main(["montecarlo", *args, "--out", str(tmp_path / "out")]) == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_a_family_study_writes_each_family_and_the_comparison(tmp_path, capsys):
    out = tmp_path / "study"
    argv = ["montecarlo", "--family", "solo,pair", "--configs", "2", "--levels", "0.5,3", "--quiet", "--out", str(out)]
    assert main([*argv, "--planners", "es,mppp,guarded", "--workers", "1"]) == 0
    doc = json.loads((out / "families.json").read_text())
    assert doc["seed_set"] == "test" and doc["seed"] == fam.SEED_SETS["test"]
    assert list(doc["families"]) == ["solo", "pair"] and doc["families"]["solo"]["k_max"] == 400
    runs = {(r["family"], r["planner"], r["level"]): r for r in doc["rows"]}
    assert len(runs) == 2 * 3 * 2
    guarded = runs[("solo", "guarded", 0.5)]
    assert set(guarded["versus"]) == {"es", "mppp"}
    es_rows = mc.summarise(list(_rows(out / "solo" / "runs.csv")))
    es = next(s for s in es_rows if s["planner"] == "es" and s["level"] == 0.5)
    assert runs[("solo", "es", 0.5)]["mean_steps"] == round(es["mean_steps"], 2)
    table = (out / "families.md").read_text()
    assert "| solo | 0.5 | GUARDED |" in table and "vs MPPP" in table
    # Every configuration is the test set's: the same seed as a plain study of that family.
    assert all(r["config"] in (0, 1) for r in _rows(out / "pair" / "runs.csv"))


def _rows(path: Path):
    import csv

    with path.open() as f:
        for r in csv.DictReader(f):
            yield {
                "config": int(r["config"]),
                "level": float(r["level"]),
                "planner": r["planner"],
                "steps": int(r["steps"]),
                "all_found": r["all_found"] == "True",
                "credits": int(r["credits"]),
                "max_credits": int(r["max_credits"]),
                "oracle_makespan": float(r["oracle_makespan"]),
                "coverage_bound": float(r["coverage_bound"]),
            }


def _row(family, planner, level, detection, steps, versus):
    return {
        "family": family,
        "planner": planner,
        "level": level,
        "detection": detection,
        "mean_steps": steps,
        "versus": {o: {"mean_step_difference": d, "wilcoxon_p": p} for o, (d, p) in versus.items()},
    }


def test_the_benchmark_flags_a_missed_detection_and_a_significant_loss():
    study = {
        "families": {"a": {}},
        "planners": ["es", "mppp", "horizon"],
        "levels": [0.5, 3.0],
        "rows": [
            _row("a", "es", 0.5, 1.0, 400, {"mppp": (300, 0.001)}),
            _row("a", "es", 3.0, 0.9, 400, {"mppp": (-100, 0.001)}),
            _row("a", "horizon", 0.5, 0.97, 60, {"es": (-340, 0.001), "mppp": (-40, 0.001)}),
            _row("a", "horizon", 3.0, 0.95, 410, {"es": (10, 0.2), "mppp": (20, 0.005)}),
        ],
    }
    checks = {c["level"]: c for c in bench_families.check(study)}
    assert not checks[0.5]["detection_met"]  # ES found everything, horizon did not
    assert checks[0.5]["versus_es"] == "faster" and checks[0.5]["steps_met"]
    assert checks[3.0]["detection_met"]  # ES missed too: nothing to match
    assert (checks[3.0]["versus_es"], checks[3.0]["versus_mppp"]) == ("same", "slower")
    assert not checks[3.0]["steps_met"]


def test_the_committed_family_study_says_what_the_docs_say():
    """The README's and docs/planners.md's sentences about the committed test-seed study."""
    results = Path(__file__).resolve().parents[1] / "bench" / "results" / "families" / "families.json"
    doc = json.loads(results.read_text())
    assert doc["seed_set"] == "test" and doc["configs"] == 30 and set(doc["families"]) == set(fam.FAMILIES)
    assert doc["planners"] == ["es", "mppp", "horizon", "guarded"]
    rows = {(r["family"], r["planner"], r["level"]): r for r in doc["rows"]}
    for (family, planner, level), r in rows.items():
        if planner == "guarded":  # never misses a configuration ES finds all in, never slower
            assert r["versus"]["es"]["only_other_found_all"] == 0, (family, level)
            assert r["detection"] >= rows[(family, "es", level)]["detection"], (family, level)
            slower = r["versus"]["es"]["mean_step_difference"] > 0 and r["versus"]["es"]["wilcoxon_p"] < 0.01
            assert not slower, (family, level)
        if planner in ("horizon", "guarded") and family == "roomy" and level == 0.5:
            assert r["mean_steps"] < rows[(family, "mppp", level)]["mean_steps"]  # with slack, guarded searches
        if planner == "horizon":  # never significantly slower than ES or MPPP
            for other in ("es", "mppp"):
                v = r["versus"][other]
                assert not (v["mean_step_difference"] > 0 and v["wilcoxon_p"] < 0.01), (family, level, other)
    # Where ES's sweep takes every step (UAVs at their block corners), guarded flies it.
    for family in ("paper", "small", "solo", "pair", "broad", "lossy"):
        for level in doc["levels"]:
            assert rows[(family, "guarded", level)]["mean_steps"] == rows[(family, "es", level)]["mean_steps"]
