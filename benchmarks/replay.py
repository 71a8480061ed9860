"""3D replay pages of every bundled scene: how long `hsplan replay` takes, as a user runs it,
how big the page is, and whether any process outlives it.

    .venv/bin/python benchmarks/replay.py [--planner harmonious] [--time 20] [--fps 30]

Each scene is planned (to its first solution within --time), then replayed with the console
script in its own process group, three times (the median wall time is reported; the first
run includes Python's imports like every later one). Bars: every replay within 5 s ("a few
seconds"), no process left in its group afterwards, problem 3's page at most 5 MB (mailable).
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from hsplan.config.data import bundled_scenes

REPLAY_BAR = 5.0  #: [s]
SIZE_BAR = 5_000_000  #: [bytes] of problem 3's page


def group_alive(group: int) -> bool:
    """Whether any process of a process group is alive (signal 0 reaches it)."""
    try:
        os.killpg(group, 0)
    except ProcessLookupError:
        return False
    return True


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--planner", default="harmonious")
    parser.add_argument("--time", type=float, default=20.0, help="planning budget [s]")
    parser.add_argument("--fps", type=int, default=30)
    args = parser.parse_args()
    hsplan = [sys.executable, "-m", "hsplan"]
    rows, failures = [], []
    with tempfile.TemporaryDirectory() as folder:
        for name in sorted(bundled_scenes()):
            out = Path(folder) / f"{name}.json"
            plan = [*hsplan, "plan", name, "--planner", args.planner, "--first"]
            planned = subprocess.run(
                [*plan, "--time", str(args.time), "--out", str(out), "--quiet"],
                capture_output=True,
                text=True,
            )
            if planned.returncode != 0:
                rows.append(f"  {name:<20} no path within {args.time:g} s: not replayed")
                continue
            page = Path(folder) / f"{name}.html"
            times, left = [], 0
            for _ in range(3):
                start = time.perf_counter()
                process = subprocess.Popen(
                    [*hsplan, "replay", str(out), "--html", str(page), "--fps", str(args.fps)],
                    start_new_session=True,
                    stdout=subprocess.PIPE,
                    stderr=subprocess.PIPE,
                )
                _, stderr = process.communicate()
                times.append(time.perf_counter() - start)
                if process.returncode != 0:
                    failures.append(f"{name}: exit {process.returncode}: {stderr.decode()}")
                time.sleep(0.2)
                left += group_alive(process.pid)
            wall = statistics.median(times)
            size = page.stat().st_size
            if wall > REPLAY_BAR:
                failures.append(f"{name}: replay took {wall:.2f} s (bar {REPLAY_BAR:g} s)")
            if left:
                failures.append(f"{name}: {left} replay(s) left a process running")
            if name == "p3_shelf" and size > SIZE_BAR:
                failures.append(f"p3_shelf: page of {size} bytes (bar {SIZE_BAR})")
            rows.append(
                f"  {name:<20} {wall:>7.2f} s {size / 1e6:>8.2f} MB   process groups left alive: {left}"
            )
    print(f"hsplan replay, median of 3 runs, {args.planner} first solutions, {args.fps} fps")
    print(f"  {'scene':<20} {'wall':>9} {'page':>11}")
    print("\n".join(rows))
    if failures:
        print("VERDICT: FAIL\n  " + "\n  ".join(failures))
        sys.exit(1)
    print(
        f"VERDICT: PASS (every replay within {REPLAY_BAR:g} s, none left a process, "
        f"p3's page within {SIZE_BAR / 1e6:g} MB)"
    )


if __name__ == "__main__":
    main()
