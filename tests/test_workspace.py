"""The workspace scripts as a user and CI run them."""

import os
import pathlib
import subprocess

import pytest

pytestmark = pytest.mark.processes  # every test here starts processes (tests/conftest.py: tiers)

REPO = pathlib.Path(__file__).resolve().parents[1]


def sh(command, **env):
    return subprocess.run(
        ["bash", "-c", command], cwd=REPO, capture_output=True, text=True, timeout=600, env={**os.environ, **env}
    )


def test_setup_is_idempotent_when_nothing_changed():
    first = sh("ros2_ws/setup.sh")
    assert first.returncode == 0, first.stderr
    again = sh("ros2_ws/setup.sh")
    assert again.returncode == 0
    assert "up to date" in again.stdout


def test_setup_rejects_unknown_options_and_helps():
    bad = sh("ros2_ws/setup.sh --frobnicate")
    assert bad.returncode == 2 and "unknown option '--frobnicate'" in bad.stderr
    assert "--refreeze" in sh("ros2_ws/setup.sh --help").stdout


def test_env_sh_puts_uavcoop_on_path():
    proc = sh("source ros2_ws/env.sh && uavcoop planners")
    assert proc.returncode == 0, proc.stderr
    assert {"es", "ppp", "mppp"} <= {line.split()[0] for line in proc.stdout.splitlines()}


def test_ci_run_fails_on_a_failing_test_and_on_no_tests(tmp_path):
    failing = tmp_path / "test_fails.py"
    failing.write_text("def test_fails():\n    assert 1 == 2\n")
    proc = sh("bash .ci/run", PYTEST_ADDOPTS=f"{failing} -p no:cacheprovider")
    assert proc.returncode == 1, proc.stdout[-2000:]
    assert "1 failed" in proc.stdout
    none = sh("bash .ci/run", PYTEST_ADDOPTS=f"{failing} -k no_test_has_this_name -p no:cacheprovider")
    assert none.returncode == 1
    assert "collected no tests" in none.stderr
