"""Every package declares what it imports (package.xml for colcon/rosdep, setup.py for pip),
every pip dependency is pinned in the workspace's requirements, and the versions agree."""

from __future__ import annotations

import ast
import re
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
PACKAGES = sorted(p.parent for p in (REPO / "src").glob("*/package.xml"))
PYTHON_PACKAGES = [p for p in PACKAGES if (p / "setup.py").exists()]
#: import name -> (rosdep key, pip distribution)
THIRD_PARTY = {
    "numpy": ("python3-numpy", "numpy"),
    "scipy": ("python3-scipy", "scipy"),
    "yaml": ("python3-yaml", "pyyaml"),
    "matplotlib": ("python3-matplotlib", "matplotlib"),
    "filterpy": ("python3-filterpy", "filterpy"),
    "mcap": ("python3-mcap", "mcap"),
    "mcap_ros2": ("python3-mcap-ros2-support", "mcap-ros2-support"),
    "foxglove": ("python3-foxglove-sdk", "foxglove-sdk"),
    "numba": ("python3-numba", "numba"),
    "distributed": ("python3-distributed", "distributed"),
}
NOT_DEPENDENCIES = {"setuptools"}  # setup.py's own import


def imports(package: Path) -> set[str]:
    names: set[str] = set()
    for path in package.rglob("*.py"):
        if "test" in path.parts:
            continue
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                names |= {alias.name.split(".")[0] for alias in node.names}
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names.add(node.module.split(".")[0])
    own = {package.name, *(p.name for p in package.iterdir() if p.is_dir())}
    return names - set(sys.stdlib_module_names) - own - NOT_DEPENDENCIES - {"__future__"}


def declared(package: Path) -> set[str]:
    text = (package / "package.xml").read_text()
    return set(re.findall(r"<(?:exec_)?depend>([\w-]+)</(?:exec_)?depend>", text))


def install_requires(package: Path) -> set[str]:
    tree = ast.parse((package / "setup.py").read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.keyword) and node.arg == "install_requires":
            return {ast.literal_eval(e) for e in node.value.elts}  # type: ignore[attr-defined]
    return set()


@pytest.mark.parametrize("package", PYTHON_PACKAGES, ids=lambda p: p.name)
def test_every_import_is_declared_in_package_xml_and_setup_py(package):
    missing_xml, missing_pip = [], []
    for name in sorted(imports(package)):
        key, pip = THIRD_PARTY.get(name, (name, None))
        if key not in declared(package):
            missing_xml.append(f"{name} (as {key})")
        if pip is not None and pip not in install_requires(package):
            missing_pip.append(pip)
    assert not missing_xml, f"{package.name}/package.xml does not declare {missing_xml}"
    assert not missing_pip, f"{package.name}/setup.py install_requires lacks {missing_pip}"


def test_the_dependency_check_sees_a_missing_declaration(tmp_path):
    pkg = tmp_path / "demo"
    (pkg / "demo").mkdir(parents=True)
    (pkg / "demo" / "node.py").write_text("import numpy\nimport rclpy\nfrom demo import x\n")
    (pkg / "package.xml").write_text("<package><exec_depend>rclpy</exec_depend></package>")
    assert imports(pkg) == {"numpy", "rclpy"}
    assert "python3-numpy" not in declared(pkg)


def test_every_pip_dependency_is_pinned_in_the_workspace_requirements():
    pinned = {
        line.split("==")[0].strip().lower()
        for line in (REPO / "ros2_ws" / "requirements.txt").read_text().splitlines()
        if "==" in line and not line.lstrip().startswith("#")
    }
    wanted = set().union(*(install_requires(p) for p in PYTHON_PACKAGES)) - {"setuptools"}
    assert wanted <= pinned, f"not pinned in ros2_ws/requirements.txt: {sorted(wanted - pinned)}"


def test_the_version_is_one_everywhere():
    import uav_coop
    from uav_coop.cli import main

    xml = re.search(r"<version>([^<]+)</version>", (REPO / "src/uav_coop/package.xml").read_text())
    setup = re.search(r'version="([^"]+)"', (REPO / "src/uav_coop/setup.py").read_text())
    assert xml and setup and xml[1] == setup[1] == uav_coop.__version__
    with pytest.raises(SystemExit) as done:
        main(["--version"])
    assert done.value.code == 0
