"""The planners: the paper's three (``coupled``, ``harmonious``, ``decoupled``) and OMPL's peers.

``coupled`` and ``harmonious`` are the LazyPRM* engine (:mod:`hsplan.planning.engine`) with
different parts; ``decoupled`` plans the base, then the arm; :mod:`.ompl_peers` adapts
OMPL's planners to hsplan's checker and metric (OMPL objects appear nowhere else).
:mod:`hsplan.planning.registry` names them for ``hsplan plan --planner``.
"""
