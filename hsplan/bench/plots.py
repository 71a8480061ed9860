"""Plots of a bench: per scene, the cost over time of every entry (median and quartile band of
the best cost so far, drawn once half the runs have a path, like the paper's Fig. 5) with the
simplified paths' cost after the budget (a diamond at the median, quartiles as error bars,
joined to the planner's final median by a dashed line), the share of runs solved over time,
and the distribution of initial-solution times."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from hsplan.bench.spec import BenchSpec

GRID = 200  #: time points of the curves
#: Where the simplified costs are drawn, past the budget: entry k at (1 + STEP * (k + 1)) * time.
STEP = 0.025


def best_cost_curves(runs: list[dict[str, Any]], times: np.ndarray) -> np.ndarray:
    """(runs, times): each run's best cost by each time, inf before its first path."""
    out = np.full((len(runs), len(times)), np.inf)
    for i, run in enumerate(runs):
        if run.get("status") != "SUCCESS":
            continue
        for point in run.get("cost_trace") or []:
            later = times >= point["time"]
            out[i, later] = np.minimum(out[i, later], point["cost"])
    return out


def write_plots(folder: Path, spec: BenchSpec, records: list[dict[str, Any]]) -> list[Path]:
    """One PNG per scene (``<scene>.png``) with the three panels; the files written."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from hsplan.io import write_atomic

    times = np.linspace(0.0, spec.time, GRID)
    written = []
    for scene in spec.scenes:
        fig, (cost_ax, solved_ax, initial_ax) = plt.subplots(1, 3, figsize=(15, 4.2))
        labels, initials = [], []
        simplified_any = False
        for k, entry in enumerate(spec.entries):
            runs = [r for r in records if r["scene"] == scene and r["entry"] == entry.label]
            if not runs:
                continue
            colour = f"C{k % 10}"
            curves = best_cost_curves(runs, times)
            with np.errstate(invalid="ignore"):
                median = np.median(curves, axis=0)
                low = np.percentile(curves, 25, axis=0)
                high = np.percentile(curves, 75, axis=0)
            shown = np.isfinite(median)
            cost_ax.plot(times[shown], median[shown], color=colour, label=entry.label)
            band = shown & np.isfinite(high)
            cost_ax.fill_between(times[band], low[band], high[band], color=colour, alpha=0.2)
            simplified = [
                r["final_cost"]
                for r in runs
                if r.get("status") == "SUCCESS" and r.get("simplified")
            ]
            if simplified:
                low_s, mid_s, high_s = np.percentile(simplified, [25, 50, 75])
                at = spec.time * (1.0 + STEP * (k + 1))
                cost_ax.errorbar(
                    [at],
                    [mid_s],
                    yerr=[[mid_s - low_s], [high_s - mid_s]],
                    color=colour,
                    marker="D",
                    markersize=5,
                    capsize=2,
                )
                if shown[-1]:
                    cost_ax.plot([times[-1], at], [median[-1], mid_s], color=colour, ls="--", lw=1)
                simplified_any = True
            solved_ax.plot(times, np.isfinite(curves).mean(axis=0), color=colour)
            labels.append(entry.label)
            initials.append(
                [r["initial_solution_time"] for r in runs if r.get("status") == "SUCCESS"]
            )
        if simplified_any:
            cost_ax.plot(
                [], [], color="grey", ls="--", marker="D", markersize=5, label="simplified"
            )
        cost_ax.set(xlabel="time [s]", ylabel="best cost (Eq. 3)", title=f"{scene}: cost")
        cost_ax.legend(fontsize=8)
        solved_ax.set(xlabel="time [s]", ylabel="share solved", ylim=(-0.02, 1.02))
        solved_ax.set_title("solved over time")
        initial_ax.boxplot([v if v else [np.nan] for v in initials], tick_labels=labels)
        initial_ax.set(ylabel="initial solution time [s]", title="initial solution time")
        initial_ax.tick_params(axis="x", labelrotation=20, labelsize=8)
        fig.tight_layout()
        buffer = _png(fig)
        plt.close(fig)
        stem = Path(scene).stem if scene.endswith((".yaml", ".yml")) else scene
        written.append(write_atomic(folder / f"{stem}.png", buffer))
    return written


def _png(fig: Any) -> bytes:
    import io

    out = io.BytesIO()
    fig.savefig(out, format="png", dpi=110)
    return out.getvalue()
