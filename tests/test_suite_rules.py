"""Rules the test suite keeps (issue: the test suite at speed), read from its source.

- No test sleeps longer than :data:`MAX_SLEEP_S`: a test waits on a condition
  (``tests/waiting.py``), and a fixed pause is either a poll interval or a documented
  exception below.
- Tests wait through ``tests/waiting.py`` only: a hand-made deadline loop
  (``time.monotonic() + ...``) outside it is refused, but for the documented exceptions.
"""

from __future__ import annotations

import ast
from pathlib import Path

TESTS = Path(__file__).resolve().parent
MAX_SLEEP_S = 0.2

#: Files that may call ``sleep`` with a computed or longer argument, and why.
SLEEP_EXCEPTIONS = {
    "waiting.py": "the helpers themselves: each sleep is one poll interval, cut at the deadline",
    "bench/durations_plugin.py": "wraps time.sleep to measure the sleeps of the tests it times",
}

#: Files that may keep a deadline of their own, and why.
DEADLINE_EXCEPTIONS = {
    "waiting.py": "the helpers themselves",
    "ros/test_foxglove.py": "an asyncio client reading frames until a deadline (each read awaits with a timeout)",
}


def _sources() -> list[Path]:
    return sorted(p for p in TESTS.rglob("*.py") if "__pycache__" not in p.parts)


def _sleep_calls(tree: ast.AST) -> list[ast.Call]:
    calls = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Call):
            func = node.func
            name = func.attr if isinstance(func, ast.Attribute) else func.id if isinstance(func, ast.Name) else None
            if name == "sleep":
                calls.append(node)
    return calls


def _is_deadline(node: ast.AST) -> bool:
    """``time.monotonic() + x`` (or ``perf_counter``, ``time``): a deadline being made."""
    if not (isinstance(node, ast.BinOp) and isinstance(node.op, ast.Add)):
        return False
    left = node.left
    return (
        isinstance(left, ast.Call)
        and isinstance(left.func, ast.Attribute)
        and left.func.attr in {"monotonic", "perf_counter", "time"}
        and isinstance(left.func.value, ast.Name)
        and left.func.value.id == "time"
    )


def test_no_test_sleeps_longer_than_a_poll_interval():
    offenders = []
    for path in _sources():
        rel = path.relative_to(TESTS).as_posix()
        if rel in SLEEP_EXCEPTIONS:
            continue
        for call in _sleep_calls(ast.parse(path.read_text(), str(path))):
            arg = call.args[0] if call.args else None
            if not (isinstance(arg, ast.Constant) and isinstance(arg.value, int | float) and arg.value <= MAX_SLEEP_S):
                offenders.append(f"{rel}:{call.lineno}: {ast.unparse(call)}")
    assert offenders == [], "wait on a condition (tests/waiting.py) instead:\n" + "\n".join(offenders)


def test_tests_wait_through_the_one_helper():
    offenders = []
    for path in _sources():
        rel = path.relative_to(TESTS).as_posix()
        if rel.startswith("bench/") or rel in DEADLINE_EXCEPTIONS:
            continue  # benchmarks time things; they are not tests that wait
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if _is_deadline(node):
                offenders.append(f"{rel}:{node.lineno}: {ast.unparse(node)}")
    assert offenders == [], "use wait_for / spin_until (tests/waiting.py):\n" + "\n".join(offenders)


def test_the_rules_catch_what_they_refuse():
    """The checks above are not vacuous: they see a long sleep and a hand-made deadline."""
    tree = ast.parse("import time\ntime.sleep(4.0)\nend = time.monotonic() + 60\nsleep(0.1)\n")
    sleeps = _sleep_calls(tree)
    assert [ast.unparse(c.args[0]) for c in sleeps] == ["4.0", "0.1"]
    assert sum(_is_deadline(n) for n in ast.walk(tree)) == 1
    assert all(key in {p.relative_to(TESTS).as_posix() for p in _sources()} for key in SLEEP_EXCEPTIONS)
    assert all(key in {p.relative_to(TESTS).as_posix() for p in _sources()} for key in DEADLINE_EXCEPTIONS)
