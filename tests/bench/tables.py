"""Regenerate, or check, every table that the docs quote from a committed result.

Two kinds of check, both from the committed files in ``tests/bench/results``:
1. each benchmark's ``NAME.md`` equals its script's ``render()`` of ``NAME.json`` (and the
   Monte Carlo and communication-sweep summaries equal their study's rendering of their
   ``summary.json``), so a result cannot change without its table;
2. each generated block in ``README.md`` and ``docs/*.md``, written as::

       <!-- generated: NAME -->
       ...
       <!-- end generated -->

   equals what :data:`BLOCKS` renders for NAME from those results.

3. ``docs/scenario.schema.json`` equals the JSON Schema generated from the scenario's
   field description (:mod:`uav_coop.scenario_fields`), whose field table is a block too.

``python tests/bench/tables.py`` checks and exits 1 naming every stale table;
``--write`` rewrites them. ``tests/core/test_docs.py`` runs the check.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import re
import sys
from collections.abc import Callable
from pathlib import Path
from types import ModuleType
from typing import Any

BENCH = Path(__file__).resolve().parent
REPO = BENCH.parents[1]
RESULTS = BENCH / "results"

#: result name -> (script, its render function): the benchmark tables.
BENCHES: dict[str, tuple[str, str]] = {
    "figure5": ("core/bench_figure5.py", "render"),
    "planner": ("core/bench_planner.py", "render"),
    "compiled": ("core/bench_compiled.py", "render"),
    "search": ("core/bench_search.py", "render"),
    "predictor": ("core/bench_predictor.py", "render"),
    "olfo": ("core/bench_olfo.py", "render"),
    "pareto": ("core/bench_pareto.py", "render"),
    "roadmap": ("core/bench_roadmap.py", "render"),
    "ingress": ("core/bench_ingress.py", "render"),
    "transit_study": ("core/bench_transit.py", "render"),
    "malformed": ("core/bench_malformed.py", "render"),
    "lockstep": ("ros/bench_lockstep.py", "render"),
    "lockstep_vs_baseline": ("ros/bench_lockstep.py", "render_baseline"),
    "raw_relay_vs_baseline": ("ros/bench_lockstep.py", "render_baseline"),
    "recording": ("ros/bench_recording.py", "render"),
    "transit_lockstep": ("ros/bench_transit_lockstep.py", "render"),
    "mission": ("ros/bench_mission.py", "render"),
    "layouts": ("ros/bench_layouts.py", "render"),
    "relay": ("ros/bench_relay.py", "render"),
    "distribution": ("ros/bench_distribution.py", "render"),
    "flood": ("ros/bench_flood.py", "render"),
    "families": ("core/bench_families.py", "render"),
    "test_durations": ("bench_durations.py", "render"),
}

BLOCK = re.compile(r"(<!-- generated: (?P<name>[\w.-]+) -->\n)(?P<body>.*?)(<!-- end generated -->)", re.S)


def _module(script: str) -> ModuleType:
    path = BENCH / script
    name = "bench_tables_" + path.stem
    if name in sys.modules:
        return sys.modules[name]
    sys.path.insert(0, str(BENCH))
    spec = importlib.util.spec_from_file_location(name, path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


def _json(path: Path) -> dict[str, Any]:
    return json.loads(path.read_text())


def render_bench(name: str, results: Path = RESULTS) -> str:
    script, function = BENCHES[name]
    render: Callable[[dict[str, Any]], str] = getattr(_module(script), function)
    return render(_json(results / f"{name}.json"))


def render_montecarlo(results: Path = RESULTS) -> str:
    from uav_coop.studies import montecarlo as mc

    doc = _json(results / "montecarlo" / "summary.json")
    return mc.summary_markdown(doc["summary"], doc["meta"])


def render_comms(results: Path = RESULTS) -> str:
    from uav_coop.studies import comms_study as cs

    doc = _json(results / "comms" / "comms_summary.json")
    return cs.summary_markdown(doc["summary"], doc["meta"])


def _tables_file(results: Path) -> dict[Path, str]:
    """Every rendered table file: path -> the text it must have."""
    files = {results / f"{name}.md": render_bench(name, results) for name in BENCHES}
    files[results / "montecarlo" / "summary.md"] = render_montecarlo(results)
    files[results / "comms" / "comms_summary.md"] = render_comms(results)
    files[results / "families" / "families.md"] = render_families(results)
    return files


def render_families(results: Path = RESULTS) -> str:
    """The family study's table (``families/families.md``) from its ``families.json``."""
    from uav_coop.studies import families as fam

    doc = _json(results / "families" / "families.json")
    return fam.families_markdown(doc["rows"], [p for p in ("es", "mppp") if p in doc["planners"]])


def _families_list(results: Path) -> str:
    """The families of the committed study, as it recorded them."""
    doc = _json(results / "families" / "families.json")
    lines = [
        "| family | grid | UAVs | targets | peak width | starts | links | k_max | what |",
        "|---|---:|---:|---:|---:|---|---|---:|---|",
    ]
    for name, f in doc["families"].items():
        lines.append(
            f"| `{name}` | {f['width']}×{f['height']} | {f['vehicles']} | {f['targets']} | {f['peak_width']:g} "
            f"| {f['starts']} | {f['comms']} | {f['k_max']} | {f['description']} |"
        )
    return "\n".join(lines) + "\n"


def _families_brief(results: Path) -> str:
    """The README's planner table: per family, each level's mean steps of every planner on the
    test seeds; † where a planner missed a target somewhere, bold where the paired test puts
    it ahead of both ES and MPPP."""
    doc = _json(results / "families" / "families.json")
    rows = {(r["family"], r["planner"], r["level"]): r for r in doc["rows"]}
    planners = doc["planners"]
    names = " / ".join(p.upper() for p in planners)
    lines = [
        "| family | " + " | ".join(f"{level:g}v: {names}" for level in doc["levels"]) + " |",
        "|---|" + "---:|" * len(doc["levels"]),
    ]
    for family in doc["families"]:
        cells = []
        for level in doc["levels"]:
            parts = []
            for p in planners:
                r = rows[(family, p, level)]
                text = f"{r['mean_steps']:.0f}" + ("†" if r["detection"] < 1.0 else "")
                ahead = [v for o, v in r["versus"].items() if o in ("es", "mppp")]
                if len(ahead) == 2 and all(v["wilcoxon_p"] < 0.01 and v["mean_step_difference"] < 0 for v in ahead):
                    text = f"**{text}**"
                parts.append(text)
            cells.append(" / ".join(parts))
        lines.append(f"| {family} | " + " | ".join(cells) + " |")
    lines += [
        "",
        f"Mean steps to find every target (k_max when one is missed; †: missed somewhere), "
        f"{doc['configs']} configurations per family and level from the `{doc['seed_set']}` seeds "
        f"(seed {doc['seed']}), the same for every planner; bold: ahead of ES and MPPP (paired Wilcoxon, p < 0.01).",
    ]
    return "\n".join(lines) + "\n"


def _body(markdown: str) -> str:
    """A table file without its '# title' line and the blank line after it."""
    lines = markdown.splitlines()
    if lines and lines[0].startswith("# "):
        lines = lines[1:]
    while lines and not lines[0].strip():
        lines = lines[1:]
    return "\n".join(lines) + "\n"


def _split_first_table(markdown: str) -> tuple[list[str], list[str], list[str]]:
    """The lines before a Markdown file's first table, the table, and the lines after it."""
    lines = markdown.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith("|"))
    end = start
    while end < len(lines) and lines[end].startswith("|"):
        end += 1
    return lines[:start], lines[start:end], lines[end:]


def _first_table(markdown: str, then: str = "") -> str:
    table = _split_first_table(markdown)[1]
    extra = [line for line in markdown.splitlines() if then and line.startswith(then)]
    return "\n".join(table + (["", *extra] if extra else [])) + "\n"


def _after_first_table(markdown: str) -> str:
    rest = [
        line for line in _split_first_table(markdown)[2] if not line.startswith("Wall time")
    ]  # the first block has it
    return "\n".join(rest).strip("\n") + "\n"


def _comms_pivot(planner: str) -> Callable[[Path], str]:
    def render(results: Path) -> str:
        from uav_coop.studies import comms_study as cs

        return cs.pivot_markdown(_json(results / "comms" / "comms_summary.json")["summary"], planner)

    return render


def _scenario_fields(results: Path) -> str:
    from uav_coop.scenario_fields import field_rows

    return field_rows()


def schema_text() -> str:
    from uav_coop.scenario_fields import json_schema

    return json.dumps(json_schema(), indent=2, ensure_ascii=False) + "\n"


def _node_parameters(results: Path) -> str:
    """The nodes' parameters, from the tuples each node declares (one source for both)."""
    from ground_planner.ground_node import PARAMETERS as GROUND
    from uav_agent.parameters import PARAMETERS as UAV
    from uav_coop_ros.foxglove_bridge import PARAMETERS as FOXGLOVE
    from uav_coop_ros.recorder import PARAMETERS as RECORDER
    from uav_coop_ros.replay import PARAMETERS as REPLAY
    from world_sim.parameters import PARAMETERS as WORLD

    lines = ["| node | parameter | default | range | meaning |", "|---|---|---|---|---|"]
    nodes = (("world_sim", WORLD), ("uavN", UAV), ("ground", GROUND), ("recorder", RECORDER))
    for node, params in (*nodes, ("foxglove_bridge", FOXGLOVE), ("replay", REPLAY)):
        for p in params:
            default = json.dumps(p.default) if isinstance(p.default, str | bool) else repr(p.default)
            whole = isinstance(p.default, int) and not isinstance(p.default, bool)
            span = "" if p.low is None else (f"{p.low} … {p.high}" if whole else f"{p.low:g} … {p.high:g}")
            lines.append(f"| `{node}` | `{p.name}` | `{default}` | {span} | {p.description.replace('|', '/')} |")
    return "\n".join(lines) + "\n"


def _horizon_options(results: Path) -> str:
    """The horizon planner's options, from its config dataclass (one source)."""
    from dataclasses import fields

    from uav_coop.search.horizon import HorizonConfig

    lines = ["| option (`--option KEY=VALUE`) | default | meaning |", "|---|---:|---|"]
    for f in fields(HorizonConfig):
        lines.append(f"| `{f.name}` | {f.default:g} | {f.metadata['doc']} |")
    return "\n".join(lines) + "\n"


def _mission(results: Path) -> str:
    from uav_coop.cli.report import mission_summary_lines

    doc = _json(results / "mission" / "results.json")
    return "```\n" + "\n".join(mission_summary_lines(doc)) + "\n```\n"


#: Generated block name -> how it renders from the results folder.
BLOCKS: dict[str, Callable[[Path], str]] = {
    **{name: (lambda results, n=name: _body(render_bench(n, results))) for name in BENCHES},
    "montecarlo": lambda results: _first_table(render_montecarlo(results), then="Wall time"),
    "montecarlo-tests": lambda results: _after_first_table(render_montecarlo(results)),
    "comms": lambda results: _body(render_comms(results)),
    "comms-mppp": _comms_pivot("mppp"),
    "comms-ppp": _comms_pivot("ppp"),
    "mission-summary": _mission,
    "families-brief": _families_brief,
    "families-list": _families_list,
    "families-table": lambda results: render_families(results),
    "horizon-options": _horizon_options,
    "ros-parameters": _node_parameters,
    "malformed-summary": lambda results: (
        "\n".join(_split_first_table(_body(render_bench("malformed", results)))[0]).strip("\n") + "\n"
    ),
    "scenario-fields": _scenario_fields,
    "test-durations": lambda results: _first_table(render_bench("test_durations", results), then="Elapsed"),
}


def documents(root: Path = REPO) -> list[Path]:
    return [root / "README.md", *sorted((root / "docs").glob("*.md"))]


def stale(results: Path = RESULTS, root: Path = REPO, write: bool = False) -> list[str]:
    """What differs from its rendering (``write``: rewrite it). Each entry names the file
    and, for a block, the block."""
    problems = []
    for path, text in _tables_file(results).items():
        if path.read_text() != text:
            problems.append(f"{path.relative_to(results.parent)}: differs from the rendering of its JSON")
            if write:
                path.write_text(text)
    schema = root / "docs" / "scenario.schema.json"
    if not schema.exists() or schema.read_text() != schema_text():
        problems.append("docs/scenario.schema.json: differs from uav_coop.scenario_fields.json_schema()")
        if write:
            schema.write_text(schema_text())
    for doc in documents(root):
        source = doc.read_text()

        def replace(match: re.Match[str], doc: Path = doc) -> str:
            name = match["name"]
            if name not in BLOCKS:
                problems.append(f"{doc.relative_to(root)}: unknown generated block {name!r} (known: {sorted(BLOCKS)})")
                return match[0]
            body = BLOCKS[name](results)
            if match["body"] != body:
                problems.append(f"{doc.relative_to(root)}: block {name!r} differs from its result")
            return match[1] + body + match[4]

        updated = BLOCK.sub(replace, source)
        if write and updated != source:
            doc.write_text(updated)
    return problems


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--write", action="store_true", help="rewrite the stale tables instead of failing")
    args = parser.parse_args(argv)
    problems = stale(write=args.write)
    for problem in problems:
        print(("rewrote " if args.write else "stale: ") + problem)
    if problems and not args.write:
        print("tables.py: run `python tests/bench/tables.py --write` after re-running the benchmark", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
