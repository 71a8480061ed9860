"""hsplan: harmonious sampling for mobile manipulation planning.

The public API is what this module exposes (``__all__``): :func:`load` a scene, :func:`plan`
it with a planner from :func:`planners`, run a :func:`benchmark`, :func:`plot` or :func:`replay`
a result. Everything else in the package is internal and may change between versions.
"""

from typing import TYPE_CHECKING, Any

from hsplan._version import __version__

if TYPE_CHECKING:
    from hsplan.api import DEFAULT_TIME, PlannerInfo, benchmark, load, plan, planners, plot, replay
    from hsplan.bench.bench import BenchRun
    from hsplan.bench.spec import BenchSpec
    from hsplan.errors import ConfigError, HsplanError, ProblemError
    from hsplan.planning.base import Planner, PlannerParams
    from hsplan.planning.result import (
        Budget,
        CostPoint,
        Counters,
        PlanPath,
        PlanResult,
        PlanStatus,
        Progress,
        Trajectory,
    )
    from hsplan.planning.simplify import SimplifyOptions
    from hsplan.problem import Problem

#: Where each public name lives: imported on first use, so that ``import hsplan`` (and the
#: command line, which imports the package first) stays fast.
_WHERE = {
    "DEFAULT_TIME": "hsplan.api",
    "PlannerInfo": "hsplan.api",
    "benchmark": "hsplan.api",
    "load": "hsplan.api",
    "plan": "hsplan.api",
    "planners": "hsplan.api",
    "plot": "hsplan.api",
    "replay": "hsplan.api",
    "BenchRun": "hsplan.bench.bench",
    "BenchSpec": "hsplan.bench.spec",
    "ConfigError": "hsplan.errors",
    "HsplanError": "hsplan.errors",
    "ProblemError": "hsplan.errors",
    "Planner": "hsplan.planning.base",
    "PlannerParams": "hsplan.planning.base",
    "Budget": "hsplan.planning.result",
    "CostPoint": "hsplan.planning.result",
    "Counters": "hsplan.planning.result",
    "PlanPath": "hsplan.planning.result",
    "PlanResult": "hsplan.planning.result",
    "PlanStatus": "hsplan.planning.result",
    "Progress": "hsplan.planning.result",
    "Trajectory": "hsplan.planning.result",
    "SimplifyOptions": "hsplan.planning.simplify",
    "Problem": "hsplan.problem",
}


def __getattr__(name: str) -> Any:
    if name in _WHERE:
        import importlib

        value = getattr(importlib.import_module(_WHERE[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'hsplan' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(__all__)


__all__ = [
    "DEFAULT_TIME",
    "BenchRun",
    "BenchSpec",
    "Budget",
    "ConfigError",
    "CostPoint",
    "Counters",
    "HsplanError",
    "PlanPath",
    "PlanResult",
    "PlanStatus",
    "Planner",
    "PlannerInfo",
    "PlannerParams",
    "Problem",
    "ProblemError",
    "Progress",
    "SimplifyOptions",
    "Trajectory",
    "__version__",
    "benchmark",
    "load",
    "plan",
    "planners",
    "plot",
    "replay",
]
