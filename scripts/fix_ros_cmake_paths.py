#!/usr/bin/env python3
"""Point the ROS wheels' exported CMake files at this interpreter's include dirs.

The PyPI ROS 2 wheels were built on a manylinux image: their
``<prefix>/share/*/cmake/*.cmake`` files (the ``*__rosidl_generator_pyExport.cmake``
ones) name that machine's Python include directory
(``/opt/python/cp311-cp311/include/python3.11``) and its numpy include directory.
CMake then stops with "Imported target ... includes non-existent path" when a
custom interface package is built.  This script rewrites every Python include
path and every numpy include path it finds there to ``sysconfig`` 's include
directory and ``numpy.get_include()`` of the interpreter that runs it.

Idempotent: a second run changes nothing.  Run it with the venv's Python after
every ``pip install`` of ROS wheels:

    $VENV/bin/python scripts/fix_ros_cmake_paths.py [--prefix $VENV] [--check]

Exit status: 0 when the files are (now) right, 1 with --check when a file would
change, 2 on a usage error.
"""

from __future__ import annotations

import argparse
import re
import sys
import sysconfig
from pathlib import Path

# A path inside a CMake string list: no quote, semicolon or whitespace.
_PY_INCLUDE = re.compile(r'(?<![^";\s])/[^";\s]*/include/python3\.\d+(?![^";\s])')
_NP_INCLUDE = re.compile(r'(?<![^";\s])/[^";\s]*/numpy/(?:_core|core)/include(?![^";\s])')


def target_paths() -> tuple[str, str]:
    import numpy  # the venv's numpy, which rosidl_generator_py compiles against

    return sysconfig.get_paths()["include"], numpy.get_include()


def fix_text(text: str, py_include: str, np_include: str) -> str:
    text = _PY_INCLUDE.sub(lambda m: py_include, text)
    return _NP_INCLUDE.sub(lambda m: np_include, text)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--prefix", default=sys.prefix,
                    help="install prefix of the ROS wheels (default: this interpreter's sys.prefix)")
    ap.add_argument("--check", action="store_true", help="report files that need fixing, change nothing")
    ap.add_argument("-q", "--quiet", action="store_true")
    args = ap.parse_args(argv)

    share = Path(args.prefix) / "share"
    if not share.is_dir():
        print(f"fix_ros_cmake_paths: --prefix {args.prefix!r} has no share/ folder (are the ROS wheels installed there?)",
              file=sys.stderr)
        return 2
    py_include, np_include = target_paths()
    if not Path(py_include, "Python.h").is_file():
        print(f"fix_ros_cmake_paths: warning: {py_include}/Python.h not found (install python3-dev)", file=sys.stderr)

    scanned = changed = 0
    for f in sorted(share.glob("*/cmake/*.cmake")):
        text = f.read_text(encoding="utf-8", errors="surrogateescape")
        if "include/python3" not in text and "numpy" not in text:
            continue
        scanned += 1
        new = fix_text(text, py_include, np_include)
        if new != text:
            changed += 1
            if args.check:
                print(f"needs fixing: {f}")
            else:
                f.write_text(new, encoding="utf-8", errors="surrogateescape")
    if not args.quiet:
        verb = "would change" if args.check else "changed"
        print(f"fix_ros_cmake_paths: {scanned} CMake files name Python/numpy include dirs, {verb} {changed} "
              f"(python: {py_include}, numpy: {np_include})")
    return 1 if (args.check and changed) else 0


if __name__ == "__main__":
    sys.exit(main())
