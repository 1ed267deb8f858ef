#!/usr/bin/env python3
"""Compile times per translation unit, from the .ninja_log of a CMake/Ninja build tree.

    tools/build_times.py [BUILD_DIR ...]        the trees' last builds (default: _skbuild build)
    tools/build_times.py --cold [--jobs 2]      first a cold build (no ccache) of the C API
                                                library into a scratch tree, timed as a whole

Ninja logs one line per output (start and end in ms); the latest line per output is its last
build. The wall time of a unit includes the time it shared the cores with the other jobs, so
the per-unit figures add up to more than the build's wall time when jobs ran in parallel.
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def last_build(log: Path) -> dict:
    """{output: seconds} of the newest entry of each output in a .ninja_log."""
    entries = {}
    for line in log.read_text().splitlines():
        if line.startswith("#"):
            continue
        start, end, _mtime, output, *_ = line.split("\t")
        entries[output] = (int(end) - int(start)) / 1000.0
    return entries


def kind(output: str) -> str:
    for pattern, name in ((r"mpc3_controller_\d+\.dir", "controller orders"),
                          (r"mpc3_discrete_\d+\.dir", "discrete samples"),
                          (r"tests/m7|m7_test", "M7 tests"),
                          (r"tests/cpp|test_", "host tests"),
                          (r"mpc3_c\.dir", "C API glue"),
                          (r"bench", "benchmarks")):
        if re.search(pattern, output):
            return name
    return "other"


def report(tree: Path, top: int) -> None:
    log = tree / ".ninja_log"
    if not log.is_file():
        print(f"{tree}: no .ninja_log (not built with Ninja yet)")
        return
    units = {o: s for o, s in last_build(log).items() if o.endswith((".o", ".obj"))}
    if not units:
        print(f"{tree}: no compiled units in the log")
        return
    print(f"\n{tree}: {len(units)} units, {sum(units.values()):.0f} s of unit time")
    groups: dict = {}
    for output, seconds in units.items():
        groups.setdefault(kind(output), []).append(seconds)
    for name, times in sorted(groups.items(), key=lambda g: -sum(g[1])):
        print(f"  {name:18s} {len(times):3d} units  total {sum(times):7.1f} s  "
              f"mean {sum(times) / len(times):5.1f} s  max {max(times):5.1f} s")
    print(f"  slowest {min(top, len(units))}:")
    for output, seconds in sorted(units.items(), key=lambda u: -u[1])[:top]:
        print(f"    {seconds:6.1f} s  {output}")


def cold_build(jobs: int) -> Path:
    tree = Path(tempfile.mkdtemp(prefix="mpc3-cold-"))
    env = dict(os.environ, CCACHE_DISABLE="1")
    env.pop("CMAKE_CXX_COMPILER_LAUNCHER", None)
    subprocess.run(["cmake", "-S", str(ROOT), "-B", str(tree), "-G", "Ninja",
                    "-DCMAKE_BUILD_TYPE=Release", "-DMPC3_BUILD_TESTS=OFF",
                    "-DMPC3_BUILD_BENCHMARKS=OFF"], check=True, env=env, stdout=subprocess.DEVNULL)
    t0 = time.monotonic()
    subprocess.run(["cmake", "--build", str(tree), "--target", "mpc3_c", "-j", str(jobs)],
                   check=True, env=env, stdout=subprocess.DEVNULL)
    print(f"cold build of libmpc3_c (no ccache, -j{jobs}): {time.monotonic() - t0:.0f} s wall")
    return tree


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("trees", nargs="*", type=Path, help="build trees (default: _skbuild build)")
    parser.add_argument("--cold", action="store_true", help="time a cold build of the C API first")
    parser.add_argument("--jobs", type=int, default=2, help="parallel jobs of the cold build")
    parser.add_argument("--top", type=int, default=8, help="how many of the slowest units to list")
    args = parser.parse_args(argv)
    trees = args.trees or [ROOT / "_skbuild", ROOT / "build"]
    if args.cold:
        trees = [cold_build(args.jobs)] + list(args.trees)
    for tree in trees:
        report(tree, args.top)
    return 0


if __name__ == "__main__":
    sys.exit(main())
