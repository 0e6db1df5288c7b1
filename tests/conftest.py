"""Shared test settings and the suite's tiers.

Hypothesis runs derandomised so that CI is reproducible.

Tiers: a test that starts a second process (a node, a script, a mission, a CLI run, a pool
of workers) carries the ``processes`` mark; ``ros2_ws/test.sh --quick`` runs the rest (the
core, conversions, the in-process node tests). The mark cannot go stale: a test without it
that starts a child process fails, naming the command, in every run. Marked tests are
collected first, so that parallel workers start the long ones before the short ones.
An expensive run that several tests assert on is made once per test run, whichever worker
asks first (``shared_runs.once``).
"""

from __future__ import annotations

import _posixsubprocess
import os
import subprocess
from collections.abc import Iterator
from typing import Any

import pytest
from hypothesis import HealthCheck, settings

settings.register_profile(
    "repo", derandomize=True, deadline=None, max_examples=60, suppress_health_check=[HealthCheck.too_slow]
)
settings.load_profile("repo")

#: Children that libraries start on their own and that are no part of the system under test:
#: Python's ``platform`` asks ``uname -p``, matplotlib's font cache asks ``fc-list`` once.
LIBRARY_CHILDREN = frozenset({"uname", "fc-list"})

_started: list[str] = []  # what the current unmarked test started


def _name(args: Any) -> str:
    argv = [os.fsdecode(a) for a in args] if isinstance(args, list | tuple) else [os.fsdecode(args)]
    return " ".join(argv)[:200]


def _program(args: Any) -> str:
    first = args[0] if isinstance(args, list | tuple) and args else args
    return os.path.basename(os.fsdecode(first))


class _ChildWatch:
    """Notes every child process started while installed (subprocess, fork, spawn)."""

    def __init__(self) -> None:
        self.execute_child = subprocess.Popen._execute_child  # type: ignore[attr-defined]
        self.fork = os.fork
        self.fork_exec = _posixsubprocess.fork_exec

    def install(self) -> None:
        watch = self

        def execute_child(popen: subprocess.Popen[Any], args: Any, *rest: Any, **kwargs: Any) -> Any:
            if _program(args) not in LIBRARY_CHILDREN:
                _started.append(_name(args))
            return watch.execute_child(popen, args, *rest, **kwargs)

        def fork() -> int:
            _started.append("os.fork()")
            return watch.fork()

        def fork_exec(*args: Any, **kwargs: Any) -> Any:
            _started.append(f"a spawned process ({_name(args[0]) if args and args[0] else '?'})")
            return watch.fork_exec(*args, **kwargs)

        subprocess.Popen._execute_child = execute_child  # type: ignore[attr-defined]
        os.fork = fork
        _posixsubprocess.fork_exec = fork_exec

    def remove(self) -> None:
        subprocess.Popen._execute_child = self.execute_child  # type: ignore[attr-defined]
        os.fork = self.fork
        _posixsubprocess.fork_exec = self.fork_exec


_WATCH = _ChildWatch()


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_protocol(item: pytest.Item, nextitem: pytest.Item | None) -> Iterator[None]:
    """Watch an unmarked test (its fixtures' set-up and tear-down included) for children."""
    watched = item.get_closest_marker("processes") is None
    _started.clear()
    if watched:
        _WATCH.install()
    try:
        yield
    finally:
        if watched:
            _WATCH.remove()


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item: pytest.Item, call: pytest.CallInfo[None]) -> Iterator[None]:
    outcome = yield
    report = outcome.get_result()
    if _started and report.when in ("call", "teardown") and report.passed:
        started = "; ".join(sorted(set(_started)))[:600]
        report.outcome = "failed"
        report.longrepr = (
            f"{item.nodeid} started a child process ({started}) but is not marked `processes`: "
            "add @pytest.mark.processes (or pytestmark in its module) so that `ros2_ws/test.sh --quick` "
            "leaves it out"
        )
        _started.clear()


@pytest.fixture(autouse=True)
def _environment_restored() -> Iterator[None]:
    """Each test starts with the environment the one before it started with: a library may
    change os.environ for good (Dask's nanny sets OMP_NUM_THREADS=1 before it spawns a worker,
    which `nproc`, and so run_mission.sh's default layout, then reads in every later test)."""
    saved = dict(os.environ)
    yield
    if os.environ != saved:
        os.environ.clear()
        os.environ.update(saved)


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """The tests that start processes first, then the slow ones (long computations, such as
    the deterministic simulation's families), so that no long test starts last and holds
    the run's end (a stable sort: each group keeps its order)."""
    items.sort(key=lambda item: (item.get_closest_marker("processes") is None, item.get_closest_marker("slow") is None))


#: Modules whose parametrised tests assert on shared runs (tests/shared_runs.py), one run per
#: parameter: a parity case, a recording.
SHARED_RUN_MODULES = ("tests/ros/test_multiprocess.py", "tests/ros/test_recording.py")


def pytest_xdist_make_scheduler(config: pytest.Config, log: Any) -> Any:
    """With ``--dist loadgroup`` (ros2_ws/test.sh): the tests of one shared run go to one
    worker together, which flies the run once while the others go on with their own. The
    group is read from the test id (module and parameter): pytest-xdist's own
    ``xdist_group`` marks do not reach its scheduler under pytest 9 (a worker renames the
    test ids, and the ids it sends are the old ones), so every test was a group of its own."""
    if config.getoption("dist") != "loadgroup":
        return None
    from xdist.scheduler import LoadScopeScheduling

    class SharedRunScheduling(LoadScopeScheduling):
        def _split_scope(self, nodeid: str) -> str:
            path, _, test = nodeid.partition("::")
            if path in SHARED_RUN_MODULES and test.endswith("]"):
                return f"{path}[{test.rsplit('[', 1)[1]}"
            return nodeid

    return SharedRunScheduling(config, log)
