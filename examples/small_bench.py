"""A small bench from Python: two planners on a bundled scene, a few trials each.

    python examples/small_bench.py [--out DIR] [--trials 3] [--samples 300]

As ``hsplan bench``: every run in its own process, the records in DIR/runs.jsonl, the
Table I report in DIR. The records are plain dicts, ready for pandas.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from statistics import median

import hsplan


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("results/example-bench"))
    parser.add_argument("--trials", type=int, default=3)
    parser.add_argument("--samples", type=int, default=300, help="sample cap of each run")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()

    spec = hsplan.BenchSpec.model_validate(
        {
            "name": "example",
            "scenes": ["p1_table"],
            "entries": [
                {"label": "Coupled", "planner": "coupled"},
                {"label": "Ours + Multi", "planner": "harmonious", "set": {"goals": "multi"}},
            ],
            "trials": args.trials,
            "time": 30.0,
            "max_samples": args.samples,
        }
    )
    run = hsplan.benchmark(spec, args.out, workers=args.workers)
    for entry in spec.entries:
        records = [r for r in run.records if r["entry"] == entry.label]
        costs = [r["raw_cost"] for r in records if r["status"] == "SUCCESS"]
        shown = f"median raw cost {median(costs):.2f}" if costs else "no path"
        print(f"{entry.label}: solved {len(costs)}/{len(records)}, {shown}")
    print(f"report: {run.folder}")


if __name__ == "__main__":
    main()
