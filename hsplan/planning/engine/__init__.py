"""The LazyPRM* engine every hsplan planner runs on (Sec. III of the paper).

:mod:`~hsplan.planning.engine.lazyprm` grows the roadmap in batches and repairs the shortest
path with LPA* (:mod:`~hsplan.planning.engine.lpastar` over
:mod:`~hsplan.planning.engine.graph`), checking only the edges a candidate path uses
(:mod:`~hsplan.planning.engine.edges`). Neighbours come from a k-d tree
(:mod:`~hsplan.planning.engine.kdtree`, :mod:`~hsplan.planning.engine.nn`). What differs
between planners is plugged in through the parts of :mod:`~hsplan.planning.engine.parts`:
the sampler, the goal source and the connector. Nothing here knows a particular planner.
"""
