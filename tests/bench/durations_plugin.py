"""A pytest plugin that records, for every test, what its time went on.

Loaded by ``tests/bench/bench_durations.py`` (``-p durations_plugin``); never by a plain test
run. For each test (setup, call and teardown together) it writes one JSON line to
``$UAV_COOP_TEST_TIMINGS/<worker>.jsonl``:

- ``wall_s``: the test's wall time;
- ``cpu_s``: CPU time of the pytest process itself (every thread);
- ``child_cpu_s``: CPU time of the child processes reaped during the test;
- ``sleep_s``: time the main thread spent in ``time.sleep``;
- ``child_alive_s``: wall time during which at least one child process started by the test
  was running (a mission, a node, a tool);
- ``children``: what those children were (a script or module name and how many times);
- ``tier``: the tier the test belongs to (``quick`` unless marked ``processes``).

It also writes a ``session`` line when pytest starts (the controller and each worker), so
that the time before it, the workspace's set-up, can be told apart.

From these the script says what each slow test waits on: its children, its sleeps, its own
CPU, or something else in the process (discovery, leases, timers).
"""

from __future__ import annotations

import json
import os
import resource
import subprocess
import threading
import time
from collections import Counter
from pathlib import Path
from typing import Any

import pytest

_OUT_ENV = "UAV_COOP_TEST_TIMINGS"

_sleep_total = 0.0
_intervals: list[list[float | None]] = []  # [start, end] of each child; end None while alive
_children: Counter[str] = Counter()
_outcomes: list[str] = []
_real_sleep = time.sleep
_real_popen_init = subprocess.Popen.__init__
_real_handle_exit = subprocess.Popen._handle_exitstatus  # type: ignore[attr-defined]


def _counting_sleep(seconds: float) -> None:
    global _sleep_total
    if threading.current_thread() is not threading.main_thread():
        _real_sleep(seconds)
        return
    start = time.monotonic()
    try:
        _real_sleep(seconds)
    finally:
        _sleep_total += time.monotonic() - start


def _command_name(args: Any) -> str:
    """A short name for a child's command line: the script or module it runs."""
    argv = [str(a) for a in args] if isinstance(args, list | tuple) else str(args).split()
    words = [os.path.basename(a) for a in argv if a and not a.startswith("-")]
    if not words:
        return "?"
    first = words[0]
    if first.startswith("python") or first in {"bash", "sh", "env", "ip", "setsid", "timeout"}:
        if "-c" in argv:
            return f"{first} -c"
        if "-m" in argv:
            index = argv.index("-m")
            if index + 1 < len(argv):
                return f"{first} -m {argv[index + 1]}"
        rest = [w for w in words[1:] if not w.replace(".", "").isdigit()]
        return f"{first} {rest[0]}" if rest else first
    return first


def _popen_init(self: subprocess.Popen[Any], args: Any, *rest: Any, **kwargs: Any) -> None:
    _real_popen_init(self, args, *rest, **kwargs)
    interval: list[float | None] = [time.monotonic(), None]
    self._uav_coop_interval = interval  # type: ignore[attr-defined]
    _intervals.append(interval)
    _children[_command_name(args)] += 1


def _handle_exitstatus(self: subprocess.Popen[Any], *args: Any, **kwargs: Any) -> None:
    _real_handle_exit(self, *args, **kwargs)
    interval = getattr(self, "_uav_coop_interval", None)
    if interval is not None and interval[1] is None:
        interval[1] = time.monotonic()


def _union_length(intervals: list[list[float | None]], start: float, end: float) -> float:
    spans = sorted((max(s or start, start), min(e if e is not None else end, end)) for s, e in intervals)
    total, reach = 0.0, start
    for s, e in spans:
        if e <= reach:
            continue
        total += e - max(s, reach)
        reach = e
    return total


def _children_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def pytest_configure(config: pytest.Config) -> None:
    if not os.environ.get(_OUT_ENV):
        raise pytest.UsageError(f"durations_plugin: set {_OUT_ENV} to the folder for its records")
    time.sleep = _counting_sleep
    subprocess.Popen.__init__ = _popen_init  # type: ignore[method-assign]
    subprocess.Popen._handle_exitstatus = _handle_exitstatus  # type: ignore[attr-defined]


def pytest_runtest_logreport(report: pytest.TestReport) -> None:
    if report.when == "call" or report.outcome != "passed":
        _outcomes.append(report.outcome)


def _outcome(outcomes: list[str]) -> str:
    """One word for a test's three phases: failed if any failed, else skipped, else passed."""
    for word in ("failed", "skipped", "passed"):
        if word in outcomes:
            return word
    return "passed"


def _write(record: dict[str, Any]) -> None:
    out = Path(os.environ[_OUT_ENV])
    out.mkdir(parents=True, exist_ok=True)
    with open(out / f"{record['worker']}.jsonl", "a", encoding="utf-8") as fh:
        fh.write(json.dumps(record) + "\n")


def pytest_sessionstart(session: pytest.Session) -> None:
    """When pytest itself started (the controller's and each worker's): what came before it
    in the command's time was set-up."""
    worker = os.environ.get("PYTEST_XDIST_WORKER", "main")
    _write({"kind": "session", "worker": worker, "started": round(time.monotonic(), 4)})


def _tier(item: pytest.Item) -> str:
    if not any(line.startswith("processes:") for line in item.config.getini("markers")):
        return "(no tiers)"  # a suite from before the tiers existed
    return "processes" if item.get_closest_marker("processes") else "quick"


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_protocol(item: pytest.Item, nextitem: pytest.Item | None) -> Any:
    global _sleep_total
    _sleep_total = 0.0
    _intervals.clear()
    _children.clear()
    _outcomes.clear()
    wall0, cpu0, child0 = time.monotonic(), time.process_time(), _children_cpu()
    yield
    wall1 = time.monotonic()
    record = {
        "nodeid": item.nodeid,
        "file": item.nodeid.split("::", 1)[0],
        "kind": "test",
        "tier": _tier(item),
        "outcome": _outcome(_outcomes),
        "wall_s": round(wall1 - wall0, 4),
        "cpu_s": round(time.process_time() - cpu0, 4),
        "child_cpu_s": round(_children_cpu() - child0, 4),
        "sleep_s": round(_sleep_total, 4),
        "child_alive_s": round(_union_length(_intervals, wall0, wall1), 4),
        "children": dict(_children.most_common()),
        "worker": os.environ.get("PYTEST_XDIST_WORKER", "main"),
        "started": round(wall0, 4),
    }
    _write(record)
