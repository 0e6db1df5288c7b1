"""docker/: every command the Dockerfile and the compose file run exists in the repo and
accepts the options they pass (images themselves are not built here)."""

import os
import pathlib
import re
import subprocess

import pytest
import yaml

REPO = pathlib.Path(__file__).resolve().parents[1]


def repo_command(argv):
    script = REPO / argv[0]
    assert script.is_file(), f"{argv[0]} is not in the repository"
    assert os.access(script, os.X_OK), f"{argv[0]} is not executable"
    return script


@pytest.mark.processes
def test_compose_services_run_repo_scripts_with_valid_options():
    compose = yaml.safe_load((REPO / "docker" / "compose.yaml").read_text())
    services = compose["services"]
    assert set(services) == {"world", "ground", "uav0", "uav1", "uav2", "uav3"}
    scenarios = {argv[argv.index("--scenario") + 1] for argv in (s["command"] for s in services.values())}
    assert len(scenarios) == 1  # every node flies the same mission
    domains = set()
    for name, service in services.items():
        argv = service["command"]
        repo_command(argv)
        domains.add(service["environment"]["ROS_DOMAIN_ID"])
        options = [a for a in argv[1:] if a.startswith("--")]
        helptext = subprocess.run([str(REPO / argv[0]), "--help"], capture_output=True, text=True).stdout
        for option in options:
            assert option in helptext, f"{name}: {argv[0]} does not document {option}"
    assert len(domains) == 1  # one ROS domain for the whole deployment
    assert [services[f"uav{i}"]["command"][1] for i in range(4)] == ["0", "1", "2", "3"]


def test_dockerfile_uses_the_setup_route_and_repo_commands():
    text = (REPO / "docker" / "Dockerfile").read_text()
    assert "ros2_ws/setup.sh" in text
    for cmd in re.findall(r'"(ros2_ws/[^"]+\.sh)"', text) + re.findall(r"(ros2_ws/\S+\.sh)", text):
        repo_command([cmd])
