"""Defaults the command line shows before anything they configure has loaded.

Each value has its one definition here and is re-exported where it belongs (the planner
registry, the bench spec), so that ``hsplan --help`` and the commands that do not plan need
not import the planners, numba or pinocchio to print them.
"""

#: The planner ``hsplan plan`` and :func:`hsplan.plan` use unless told otherwise (coupled: it
#: reaches a first path soonest in open rooms; see the README's benchmarks).
DEFAULT_PLANNER = "coupled"

#: Time for simplifying a path after planning [s] (``hsplan plan``, benches).
DEFAULT_SIMPLIFY_TIME = 0.5
