"""What every benchmark script shares: where results live, the ``--out`` rule, the machine
record, and writing a result as JSON plus the Markdown table rendered from that JSON.

A benchmark writes files only when asked (``--out DIR``); without it it prints its table.
The Markdown is always rendered from the JSON document as it reads back from disk, so that
``tests/bench/tables.py`` can re-render every committed table from its committed result and
catch a result that changed without its table.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import os
import platform
import signal
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

from uav_coop.cli.common import positive_int as positive
from uav_coop.outputs import strict_json, write_text

BENCH = Path(__file__).resolve().parent
RESULTS = BENCH / "results"  # the committed results (outside the Python packages)
REPO = BENCH.parents[1]
WS = REPO / "ros2_ws"

Render = Callable[[dict[str, Any]], str]


def add_out_argument(parser: argparse.ArgumentParser, names: str) -> None:
    """``--out DIR``: the only way a benchmark writes anything."""
    parser.add_argument(
        "--out",
        type=Path,
        metavar="DIR",
        help=f"write {names} into DIR (the committed copies live in tests/bench/results); "
        "without --out nothing is written and the table is printed",
    )


def int_list(text: str) -> list[int]:
    """An argparse type: comma-separated integers of at least 1, e.g. ``4,16``."""
    return [positive(part.strip()) for part in text.split(",") if part.strip()] or _empty(text)


def float_list(text: str) -> list[float]:
    """An argparse type: comma-separated non-negative numbers, ``inf`` allowed, e.g. ``5,15,inf``."""
    values = []
    for part in (p.strip() for p in text.split(",")):
        if not part:
            continue
        try:
            value = float(part)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{part!r} is not a number") from None
        if math.isnan(value) or value < 0:
            raise argparse.ArgumentTypeError(f"{part!r} must be a number of at least 0")
        values.append(value)
    return values or _empty(text)


def _empty(text: str) -> list:  # type: ignore[type-arg]
    raise argparse.ArgumentTypeError(f"{text!r} names no value")


def die_with_parent() -> Callable[[], None]:
    """A ``Popen(preexec_fn=...)``: the child gets SIGTERM when this process ends, however it
    ends, so that a killed benchmark leaves no helper node running on the ROS domain it
    claimed (the claim ends with it, and the next mission there would hear the helper). The
    C function is looked up here, in the parent: the child only calls it."""
    import ctypes
    import signal

    prctl = ctypes.CDLL(None, use_errno=True).prctl
    pr_set_pdeathsig = 1  # <linux/prctl.h>
    return lambda: prctl(pr_set_pdeathsig, signal.SIGTERM)


def machine() -> dict[str, Any]:
    return {"cpus": os.cpu_count(), "python": platform.python_version(), "platform": platform.platform()}


def round_trip(doc: dict[str, Any]) -> dict[str, Any]:
    """The document as it reads back from its JSON file (tuples become lists, and so on)."""
    return json.loads(json.dumps(strict_json(doc), allow_nan=False))


def publish(doc: dict[str, Any], name: str, render: Render, out: Path | None) -> str:
    """Render ``doc`` (as it reads back from JSON) and print it; with ``out``, write
    ``out/name.json`` and ``out/name.md``. Returns the Markdown."""
    doc = round_trip(doc)
    text = render(doc)
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        write_atomic(out / f"{name}.json", json.dumps(doc, indent=1, allow_nan=False) + "\n")
        write_atomic(out / f"{name}.md", text)
        print(f"wrote {out / name}.json and .md", file=sys.stderr)
    print(text)
    return text


def write_atomic(path: Path, text: str) -> None:
    write_text(path, text)  # a fresh temporary and a rename: never through a planted link


def load(name: str, results: Path = RESULTS) -> dict[str, Any]:
    return json.loads((results / f"{name}.json").read_text())


def run_mission_sh(
    args: list[str], timeout: float, env: dict[str, str] | None = None
) -> subprocess.CompletedProcess[str]:
    """``ros2_ws/run_mission.sh ARGS --timeout T`` in a session of its own, its output kept;
    ``RuntimeError`` (with the end of what it said) if it fails or does not end within
    ``T + 120`` s, when the whole session is stopped: killing the script alone would leave its
    nodes holding the pipes, and the wait for its output would never end."""
    argv = [str(WS / "run_mission.sh"), *args, "--timeout", str(timeout)]
    proc = subprocess.Popen(
        argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True, env=env
    )
    try:
        out, err = proc.communicate(timeout=timeout + 120)
    except subprocess.TimeoutExpired:
        for sig in (signal.SIGTERM, signal.SIGKILL):
            with contextlib.suppress(ProcessLookupError):
                os.killpg(proc.pid, sig)
            with contextlib.suppress(subprocess.TimeoutExpired):
                proc.wait(timeout=10)
                break
        _, err = proc.communicate()
        raise RuntimeError(
            f"run_mission.sh {' '.join(args)} did not end within {timeout + 120:g} s:\n{err[-2000:]}"
        ) from None
    if proc.returncode != 0:
        raise RuntimeError(f"run_mission.sh {' '.join(args)} failed:\n{err[-2000:]}")
    return subprocess.CompletedProcess(argv, proc.returncode, out, err)
