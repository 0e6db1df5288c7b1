"""Benchmark of the search planners over named families of missions (issue: the search
planner's guarantee).

Flies ``uavcoop montecarlo --family`` (``uav_coop.studies.families``: grids 20–100 a side and
non-square, 1–8 UAVs, 1–6 targets, peak widths 3–6, spread and shared starts, perfect and
lossy links) on a seed set (default ``test``: the configurations no option was chosen on),
then checks each candidate planner family by family and level by level:

1. detection 100 % wherever ES has 100 %;
2. mean steps below ES's and MPPP's where the paired Wilcoxon test tells them apart
   (p < 0.01), and never significantly above either.

With --out DIR writes DIR/families.json, DIR/families.md and the study in DIR/families/
(one folder per family with runs.csv and summary.json, and the families table); committed:
tests/bench/results. With --study DIR the checks run on a study already flown.
Run: source ros2_ws/env.sh && python tests/bench/core/bench_families.py [--configs N] [--out DIR]
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path
from typing import Any

from uav_coop.cli import main as uavcoop

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from benchlib import add_out_argument, machine, positive, publish

SIGNIFICANCE = 0.01
CANDIDATES = ("horizon", "guarded")


def check(study: dict[str, Any]) -> list[dict[str, Any]]:
    """One row per candidate, family and level: the two checks of the module docstring."""
    rows = {(r["family"], r["planner"], r["level"]): r for r in study["rows"]}
    out = []
    for family in study["families"]:
        for planner in (p for p in CANDIDATES if p in study["planners"]):
            for level in study["levels"]:
                mine, es = rows[(family, planner, level)], rows[(family, "es", level)]
                detection_ok = es["detection"] < 1.0 or mine["detection"] == 1.0
                verdicts = {}
                for other in ("es", "mppp"):
                    v = mine["versus"][other]
                    apart = v["wilcoxon_p"] < SIGNIFICANCE
                    verdicts[other] = (
                        "faster" if apart and v["mean_step_difference"] < 0 else "slower" if apart else "same"
                    )
                out.append(
                    {
                        "family": family,
                        "planner": planner,
                        "level": level,
                        "detection": mine["detection"],
                        "es_detection": es["detection"],
                        "detection_met": detection_ok,
                        "versus_es": verdicts["es"],
                        "versus_mppp": verdicts["mppp"],
                        "steps_met": "slower" not in verdicts.values(),
                    }
                )
    return out


def render(doc: dict[str, Any]) -> str:
    checks = doc["checks"]
    lines = [
        "# Search planners over families of missions",
        "",
        f"Machine: {doc['machine']['cpus']} CPUs. Seed set `{doc['seed_set']}` (seed {doc['seed']}), "
        f"{doc['configs']} configurations per family and level, levels {', '.join(f'{u:g}' for u in doc['levels'])}; "
        f"{doc['wall_seconds']:.0f} s.",
        "",
        "| planner | checks | detection 100 % where ES's is | faster than ES (p < 0.01) | as fast as ES "
        "| slower than ES | faster than MPPP | as fast as MPPP | slower than MPPP |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for planner in dict.fromkeys(c["planner"] for c in checks):
        mine = [c for c in checks if c["planner"] == planner]
        count = {
            (key, verdict): sum(1 for c in mine if c[key] == verdict)
            for key in ("versus_es", "versus_mppp")
            for verdict in ("faster", "same", "slower")
        }
        det = sum(1 for c in mine if c["detection_met"])
        lines.append(
            f"| {planner.upper()} | {len(mine)} | {det}/{len(mine)} | {count[('versus_es', 'faster')]} "
            f"| {count[('versus_es', 'same')]} | {count[('versus_es', 'slower')]} "
            f"| {count[('versus_mppp', 'faster')]} | {count[('versus_mppp', 'same')]} "
            f"| {count[('versus_mppp', 'slower')]} |"
        )
    missed = [c for c in checks if not (c["detection_met"] and c["steps_met"])]
    lines += ["", "Checks not met (family, u, planner: its detection and ES's; its steps against ES / MPPP):", ""]
    for c in missed:
        lines.append(
            f"- {c['family']} {c['level']:g}v {c['planner']}: {100 * c['detection']:.1f} % "
            f"(ES {100 * c['es_detection']:.1f} %); {c['versus_es']} / {c['versus_mppp']}"
        )
    if not missed:
        lines.append("- none")
    return "\n".join(lines) + "\n"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--configs", type=positive, default=30, help="configurations per family and level (default 30)")
    parser.add_argument("--family", default="all", help="families, comma-separated, or all (default all)")
    parser.add_argument("--seed-set", choices=("tune", "test"), default="test", help="seed set (default test)")
    parser.add_argument("--workers", type=positive, default=None, help="worker processes (default: one per core)")
    parser.add_argument(
        "--study", type=Path, help="check the study in this folder (its families.json) instead of flying one"
    )
    add_out_argument(parser, "families.json, families.md and the study (families/)")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="uavcoop-families-") as scratch:  # the study, without --out
        if args.study is None:
            folder = args.out / "families" if args.out else Path(scratch)
            argv = ["montecarlo", "--family", args.family, "--seed-set", args.seed_set, "--configs", str(args.configs)]
            argv += ["--out", str(folder)] + (["--workers", str(args.workers)] if args.workers else [])
            if uavcoop(argv) != 0:
                return 1
        else:
            folder = args.study
        try:
            study = json.loads((folder / "families.json").read_text())
        except (OSError, ValueError) as exc:
            raise SystemExit(f"no family study in {folder}: {exc}") from None
    doc = {
        "machine": machine(),
        "seed_set": study["seed_set"],
        "seed": study["seed"],
        "configs": study["configs"],
        "levels": study["levels"],
        "wall_seconds": study["wall_seconds"],
        "checks": check(study),
    }
    publish(doc, "families", render, args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
