"""Point the ROS 2 wheels' exported CMake targets at this venv's Python and numpy.

The wheels were built on another machine and their ``share/*/cmake/*Export.cmake`` files
name that machine's include directories (``/opt/python/cp311-cp311/...``); CMake refuses to
generate a build that uses them. Rewrite those paths to the real ones. Idempotent.
"""

from __future__ import annotations

import re
import sys
import sysconfig
from pathlib import Path

import numpy

# The build machine's paths, as the wheels record them.
FOREIGN_PYTHON = re.compile(r"/opt/python/cp3\d+-cp3\d+/include/python3\.\d+")
FOREIGN_NUMPY = re.compile(r"/opt/python/cp3\d+-cp3\d+/lib/python3\.\d+/site-packages/numpy/_?core/include")


def main() -> int:
    prefix = Path(sys.prefix)
    python_include = sysconfig.get_paths()["include"]
    numpy_include = numpy.get_include()
    if not Path(python_include, "Python.h").exists():
        print(f"fix_cmake_paths: no Python.h in {python_include}; install the Python headers", file=sys.stderr)
        return 1
    changed = 0
    for path in sorted(prefix.glob("share/*/cmake/*Export.cmake")):
        text = path.read_text()
        fixed = FOREIGN_NUMPY.sub(numpy_include, FOREIGN_PYTHON.sub(python_include, text))
        if fixed != text:
            path.write_text(fixed)
            changed += 1
    print(f"fix_cmake_paths: {changed} CMake export file(s) rewritten")
    return 0


if __name__ == "__main__":
    sys.exit(main())
