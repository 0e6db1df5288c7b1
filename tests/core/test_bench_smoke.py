"""Every core benchmark runs at a tiny size: --help prints and writes nothing, a run without
--out writes nothing, and with --out it writes its JSON and the Markdown its render() makes
from that JSON (so the committed tables can always be re-rendered)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
BENCH = REPO / "tests" / "bench"
sys.path.insert(0, str(BENCH))
import tables  # noqa: E402

pytestmark = pytest.mark.processes  # every test here starts processes (tests/conftest.py: tiers)

#: script -> (tiny arguments, the result names it writes, other files it writes)
TINY = {
    "core/bench_figure5.py": ([], ["figure5"], []),
    "core/bench_planner.py": (["--grids", "20", "--teams", "2", "--skip-montecarlo"], ["planner"], []),
    "core/bench_compiled.py": (["--rounds", "1", "--grids", "20", "--edt-grids", "20"], ["compiled"], []),
    "core/bench_search.py": (
        ["--configs", "1", "--levels", "0.5,1", "--workers", "1"],
        ["search"],
        ["montecarlo/summary.json", "montecarlo/kaplan_meier.png", "montecarlo/figure6.png"],
    ),
    "core/bench_families.py": (
        ["--configs", "1", "--family", "solo", "--workers", "1"],
        ["families"],
        ["families/families.json", "families/solo/runs.csv"],
    ),
    "core/bench_predictor.py": (["--seeds", "1", "--intervals", "40"], ["predictor"], ["predictor_accuracy.png"]),
    "core/bench_roadmap.py": (["--maps", "1", "--grids", "20", "--samples", "30"], ["roadmap"], []),
    "core/bench_malformed.py": (["--repeats", "1", "--corpus-only", "--only", "bad_g*"], ["malformed"], []),
    "core/bench_pareto.py": (["--repeats", "1", "--grids", "20", "--teams", "2"], ["pareto"], ["pareto_front.png"]),
    "core/bench_ingress.py": (["--seeds", "1", "--workers", "1", "--no-ros"], ["ingress"], []),
    "core/bench_transit.py": (
        ["--seeds", "1", "--workers", "2", "--ranges", "15"],
        ["transit_study"],
        ["transit_study.png"],
    ),
    "bench_durations.py": (
        ["--label", "tiny", "--workers", "0", "tests/core/test_stats.py"],
        ["test_durations"],
        [],
    ),
    "core/bench_olfo.py": (
        ["--configs", "1", "--teams", "2", "--timing-steps", "3", "--planners", "mppp"],
        ["olfo"],
        [],
    ),
}


def run(script: str, *args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "MPLBACKEND": "Agg"}
    return subprocess.run(
        [sys.executable, str(BENCH / script), *args], capture_output=True, text=True, cwd=cwd, env=env, timeout=600
    )


@pytest.mark.parametrize("script", sorted(TINY))
def test_help_prints_and_writes_nothing(script, tmp_path):
    proc = run(script, "--help", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert "--out" in proc.stdout and "usage:" in proc.stdout
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow
@pytest.mark.parametrize("script", sorted(TINY))
def test_a_tiny_run_writes_its_results_only_with_out(script, tmp_path):
    args, names, extra = TINY[script]
    quiet = tmp_path / "quiet"
    quiet.mkdir()
    proc = run(script, *args, cwd=quiet)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert list(quiet.iterdir()) == [], "a run without --out wrote files"
    assert "|" in proc.stdout  # it printed its table
    out = tmp_path / "out"
    proc = run(script, *args, "--out", str(out), cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr[-3000:]
    for name in names:
        doc = json.loads((out / f"{name}.json").read_text())
        assert (out / f"{name}.md").read_text() == tables.render_bench(name, out)
        assert doc["machine"]["cpus"] >= 1
    for name in extra:
        assert (out / name).stat().st_size > 0


@pytest.mark.parametrize(
    ("script", "bad"), [("core/bench_roadmap.py", ["--maps", "0"]), ("core/bench_planner.py", ["--grids", "x"])]
)
def test_bad_sizes_are_refused_by_argparse(script, bad, tmp_path):
    proc = run(script, *bad, cwd=tmp_path)
    assert proc.returncode == 2 and "error:" in proc.stderr
    assert list(tmp_path.iterdir()) == []
