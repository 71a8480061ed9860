"""Path simplification: shorter paths from the same planner output, checked as the engine checks.

What a roadmap or tree hands out is a piecewise-linear path with the detours its vertices
leave. Every planner's path goes through :func:`simplify_path` before anyone executes it (the
OMPL peers through OMPL's own ``PathSimplifier`` instead, :mod:`hsplan.planning.planners.ompl_peers`).
It repeats, until its time or round budget ends or a round finds nothing:

1. *Vertex reduction*: waypoint ``i + 1`` is dropped where the straight edge ``i -> i + 2`` is
   free (OMPL's ``reduceVertices``), at alternating parities so that the edges tried in one
   batch never overlap; at the end, waypoints on a straight line are dropped too (checked all
   the same: they would only be corners to time).
2. *Shortcuts between any two points*: two arc-length positions ``s1 < s2`` drawn along the
   path (not only at waypoints; the span log-uniform, so that short shortcuts, the ones still
   free in a narrow passage, are tried as often as long ones); the sub-path between them is replaced by the
   straight edge when it is free (Geraerts and Overmars 2007; OMPL's ``shortcutPath``).
3. *Partial shortcuts* (holonomic bases only): the same, but only one coordinate group (the base's x, y, theta, or
   the arm) moves straight from its value at ``s1`` to its value at ``s2``, while the others
   keep their motion along the path (OMPL's ``partialShortcutPath``): the base's detour is
   cut while the arm still unfolds where it did.
4. *Corner cutting* (``smooth``, off by default; holonomic bases only): every corner ``b`` of ``a -> b -> c`` is
   replaced by the points a quarter of the way along its two edges (Chaikin's scheme, one
   step of a quadratic B-spline, as OMPL's ``smoothBSpline``), where the new edge is free.

Each step draws a batch of candidates and checks together the few most promising ones that
fit together (largest gain per length of new edge, since a free edge costs its full check),
then applies those found free. A candidate is free when its
new waypoints are free and its new edges pass the engine's edge check
(:func:`hsplan.planning.engine.edges.check_edges`: bisection order, early exit, wrap-aware) at the
*verification* resolution, a quarter of the planner's: that is the resolution of the final
re-check every path must pass (:func:`hsplan.planning.plan`), and the engine's own accepted
paths are confirmed at it too. A path is only ever replaced by a strictly shorter one under
the Eq. 3 metric, and its first and last waypoints are never moved.

With a differential drive (:mod:`hsplan.robot.drive`), a new edge is the drive's motion (turn,
drive, turn): its gain is measured with the motion's cost, its check follows the motion, and
the path is expanded to the motion's corners after every step, so it stays drivable.

Randomness comes from the ``numpy.random.Generator`` passed in; with a round budget and no
time limit the result depends on the seed alone.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from time import perf_counter

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from hsplan.defaults import DEFAULT_SIMPLIFY_TIME
from hsplan.limits import MAX_TIME
from hsplan.planning.engine import edges
from hsplan.robot.drive import Drive
from hsplan.robot.metric import along, difference, distance, wrap_angle

#: Candidates drawn per step and round, and the most of them checked (the most promising
#: that fit together): few, so that what one round applies is seen by the next one's draws.
BATCH = 8
CHECKED = 1
#: Shortest span of a shortcut, as a share of the path's length.
SHORTEST_SPAN = 0.02
#: A change that shortens the path by less than this [metric units] is not worth a check.
MIN_GAIN = 1e-6
#: Partial shortcuts per round (each checks PARTIAL_POINTS + 1 edges).
PARTIAL_BATCH = 8
#: Interior points a partial shortcut moves at least (the path is subdivided to that many).
PARTIAL_POINTS = 4
#: A step is started only if this many times its longest run so far still ends before the
#: deadline (its runs vary: the candidates' edges are of every length).
MARGIN = 1.5
#: Rounds in a row that apply nothing before simplification ends early.
PATIENCE = 12


#: Rounds of a simplification without a clock (a planning budget without a time limit is
#: deterministic, and so is its simplification): about what 0.5 s allows on the bundled
#: problems.
DETERMINISTIC_ROUNDS = 25


class SimplifyOptions(BaseModel):
    """How long simplification may run, and whether it also cuts corners."""

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)

    time: float | None = Field(
        default=DEFAULT_SIMPLIFY_TIME,
        gt=0,
        le=MAX_TIME,
        description="Wall-clock limit [s]; None: the round budget alone (deterministic).",
    )
    rounds: int | None = Field(
        default=None,
        ge=1,
        le=100_000,
        description="Most rounds of the steps; None: unbounded (with a time limit), or "
        "DETERMINISTIC_ROUNDS without one.",
    )
    smooth: bool = Field(default=False, description="Also cut corners (Chaikin / B-spline).")

    def without_clock(self) -> SimplifyOptions:
        """The same simplification bounded by rounds alone (the same result for the same
        seed): what :func:`hsplan.planning.plan` runs for a budget without a time limit."""
        return self.model_copy(update={"time": None})

    @property
    def round_budget(self) -> int | None:
        """Most rounds: ``rounds``, or DETERMINISTIC_ROUNDS without a clock; None: unbounded."""
        if self.rounds is not None:
            return self.rounds
        return DETERMINISTIC_ROUNDS if self.time is None else None


@dataclass(frozen=True)
class SimplifyOutcome:
    """What :func:`simplify_path` did."""

    path: np.ndarray  #: (k, dof), never longer than the input, same first and last waypoint
    cost: float  #: its Eq. 3 length
    time: float  #: [s]


@dataclass(frozen=True)
class PathSpace:
    """The space a path lives in: the metric, the checker and the check resolution."""

    are_free: Callable[[np.ndarray], np.ndarray]  #: (n, dof) -> (n,) bool
    weights: np.ndarray  #: Eq. 3 weights (dof,)
    wraps: np.ndarray  #: (dof,) bool: entries on the circle
    resolution: float  #: edge check step [metric units]: the verification resolution
    groups: tuple[np.ndarray, ...]  #: coordinate groups a partial shortcut moves alone
    #: How the base moves (None or holonomic: straight edges). A differential drive makes
    #: every new edge its motion: costed and checked as such, expanded to its corners.
    drive: Drive | None = None

    @property
    def straight(self) -> bool:
        return self.drive is None or self.drive.straight

    def cost(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """The cost of the new edges a[i] -> b[i] (n,)."""
        if self.straight:
            return np.atleast_1d(distance(a, b, self.weights, self.wraps))
        assert self.drive is not None
        return np.atleast_1d(self.drive.cost(np.atleast_2d(a), np.atleast_2d(b)))

    def lengths(self, path: np.ndarray) -> np.ndarray:
        return self.cost(path[:-1], path[1:])

    def expand(self, path: np.ndarray) -> np.ndarray:
        """The path with every edge made of the drive's pieces (a straight path as it is)."""
        return path if self.straight or self.drive is None else self.drive.expand(path)

    def point(self, path: np.ndarray, cum: np.ndarray, s: np.ndarray) -> np.ndarray:
        """Points (n, dof) at arc lengths ``s`` (n,) along ``path`` with cumulative ``cum``."""
        return along(path, cum, s, self.wraps)

    def free_edges(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """(n,) True where the edges a[i] -> b[i] pass the engine's edge check."""
        if len(a) == 0:
            return np.zeros(0, dtype=bool)
        check = edges.check_edges(
            self.are_free,
            a,
            b,
            self.resolution,
            self.weights,
            self.wraps,
            abort=False,
            drive=self.drive,
        )
        return check.verdicts == edges.VALID


def base_and_arm(dof: int) -> tuple[np.ndarray, ...]:
    """The coordinate groups of a mobile manipulator: the base (x, y, theta) and the arm."""
    return (np.arange(3), np.arange(3, dof))


@dataclass(frozen=True)
class _Change:
    """Replace the path strictly between arc lengths ``s1`` and ``s2`` by ``points``."""

    s1: float
    s2: float
    points: np.ndarray  #: (m, dof): the new waypoints from s1 to s2, both included
    gain: float  #: metric length saved


def simplify_path(
    path: np.ndarray,
    space: PathSpace,
    options: SimplifyOptions,
    rng: np.random.Generator,
) -> SimplifyOutcome:
    """A shorter path with the same ends, every new edge and waypoint checked free (module
    docstring); ``path`` (k, dof) itself is valid at ``space.resolution``."""
    started = perf_counter()
    deadline = started + options.time if options.time is not None else np.inf
    most = options.round_budget or 10**9
    path = _without_repeats(np.array(path, dtype=float))
    idle = 0
    rounds = 0
    steps = [_reduce_vertices, _shortcuts]
    # Partial shortcuts and cut corners move the base off its drive's pieces: holonomic only.
    if space.straight:
        steps.append(_partial_shortcuts)
        if options.smooth:
            steps.append(_cut_corners)
    # A step is not started when MARGIN times the longest one of its kind so far would end
    # past the deadline: the time limit holds to about one short step.
    longest = dict.fromkeys(steps, 0.0)
    while rounds < most and idle < PATIENCE and perf_counter() < deadline:
        rounds += 1
        done = 0
        for step in steps:
            now = perf_counter()
            if len(path) < 2 or now + MARGIN * longest[step] >= deadline:
                continue
            changes = step(path, space, rng)
            path, n = _apply(path, space, changes)
            path = space.expand(path) if n else path
            longest[step] = max(longest[step], perf_counter() - now)
            done += n
        idle = 0 if done else idle + 1
    for parity in range(2):  # waypoints left on straight lines would only be corners to time
        # (a drive's corners are not: the path is expanded to them again)
        if space.straight and perf_counter() + MARGIN * longest[_reduce_vertices] < deadline:
            path, _ = _apply(path, space, _drop_straight(path, space, parity))
            path = space.expand(path)
    path = _without_repeats(path)
    cost = float(space.lengths(path).sum()) if len(path) > 1 else 0.0
    return SimplifyOutcome(path, cost, perf_counter() - started)


def _cumulative(path: np.ndarray, space: PathSpace) -> np.ndarray:
    return np.concatenate([[0.0], np.cumsum(space.lengths(path))])


def _skips(path: np.ndarray, space: PathSpace, first: int) -> tuple[list[_Change], np.ndarray]:
    """Every other waypoint from ``first + 1`` skipped by the edge ``i -> i + 2`` (edges that
    never overlap), each with its gain (may be ~0: a waypoint on a straight line)."""
    cum = _cumulative(path, space)
    i = np.arange(first, len(path) - 2, 2)
    a, b = path[i], path[i + 2]
    gain = (cum[i + 2] - cum[i]) - space.cost(a, b)
    changes = [
        _Change(float(cum[j]), float(cum[j + 2]), np.stack([path[j], path[j + 2]]), max(g, 0.0))
        for j, g in zip(i.tolist(), gain.tolist(), strict=True)
    ]
    return changes, gain


def _reduce_vertices(path: np.ndarray, space: PathSpace, rng: np.random.Generator) -> list[_Change]:
    """The most promising waypoints a straight edge can skip, shortening the path."""
    if len(path) < 3:
        return []
    changes, gain = _skips(path, space, int(rng.integers(2)))
    shorter = [c for c, g in zip(changes, gain.tolist(), strict=True) if g > MIN_GAIN]
    return _checked(path, space, shorter, [np.zeros((0, path.shape[1]))] * len(shorter))


def _drop_straight(path: np.ndarray, space: PathSpace, first: int) -> list[_Change]:
    """Every skippable waypoint of parity ``first + 1`` that lies on a straight line (checked
    all the same: its skip is an edge the path did not have)."""
    if len(path) < 3:
        return []
    changes, gain = _skips(path, space, first)
    line = [c for c, g in zip(changes, gain.tolist(), strict=True) if -1e-12 < g <= 1e-9]
    if not line:
        return []
    free = space.free_edges(
        np.stack([c.points[0] for c in line]), np.stack([c.points[1] for c in line])
    )
    return [c for c, ok in zip(line, free.tolist(), strict=True) if ok]


def _draw_spans(
    path: np.ndarray, cum: np.ndarray, rng: np.random.Generator, count: int = BATCH
) -> tuple[np.ndarray, np.ndarray]:
    """``count`` pairs of arc lengths s1 < s2 along the path: s1 uniform, the span
    log-uniform between SHORTEST_SPAN of the path and all of it (long shortcuts pay most,
    short ones are the ones still free in a narrow passage). An end drawn within a
    millimetre of a waypoint snaps to it (no near-duplicate waypoints)."""
    length = cum[-1]
    span = length * np.exp(rng.uniform(np.log(SHORTEST_SPAN), 0.0, count))
    first = rng.random(count) * np.maximum(length - span, 0.0)
    s = np.column_stack([first, np.minimum(first + span, length)])
    near = np.abs(s[..., None] - cum).argmin(axis=-1)
    s = np.where(np.abs(cum[near] - s) < 1e-3, cum[near], s)
    return s[:, 0], s[:, 1]


def _end_points(
    path: np.ndarray, cum: np.ndarray, s: np.ndarray, space: PathSpace
) -> tuple[np.ndarray, np.ndarray]:
    """Points at ``s``, exactly the waypoint where ``s`` is one; and which are new."""
    points = space.point(path, cum, s)
    at = np.searchsorted(cum, s)
    exact = (at < len(cum)) & (cum[np.minimum(at, len(cum) - 1)] == s)
    points[exact] = path[at[exact]]
    return points, ~exact


def _segment_of(cum: np.ndarray, s: float) -> int:
    """The segment holding arc length ``s`` strictly inside it."""
    return int(np.clip(np.searchsorted(cum, s, side="right") - 1, 0, len(cum) - 2))


def _leftovers(path: np.ndarray, cum: np.ndarray, change: _Change) -> tuple[np.ndarray, np.ndarray]:
    """The edges (a, b) (0-2 rows each) left of the path's edges that ``change``'s ends split:
    a piece of a checked edge has other check states than the edge (points of the same line
    spaced by the piece's own length), so it is checked as a new edge."""
    a, b = [], []
    if change.s1 not in cum:
        a.append(path[_segment_of(cum, change.s1)])
        b.append(change.points[0])
    if change.s2 not in cum:
        a.append(change.points[-1])
        b.append(path[_segment_of(cum, change.s2) + 1])
    dof = path.shape[1]
    return np.reshape(a, (-1, dof)), np.reshape(b, (-1, dof))


def _checked(
    path: np.ndarray, space: PathSpace, changes: list[_Change], new_states: list[np.ndarray]
) -> list[_Change]:
    """The changes whose new states (``new_states[k]``, (m, dof)) are free and whose every
    new edge passes the edge check: one batch of state checks, one of edge checks."""
    cum = _cumulative(path, space)
    # Only the most promising changes that can all be applied together are checked: a free
    # edge costs its full check (its length / resolution states), so the gain is weighed
    # against the length to check, and a free change that overlaps a better one would be
    # checked for nothing.
    keep = _compatible(cum, changes, space)[:CHECKED]
    changes = [changes[k] for k in keep]
    new_states = [new_states[k] for k in keep]
    if not changes:
        return []
    ok = np.ones(len(changes), dtype=bool)
    sizes = [len(states) for states in new_states]
    if sum(sizes):
        free = space.are_free(np.concatenate([st for st in new_states if len(st)]))
        np.logical_and.at(ok, np.repeat(np.arange(len(changes)), sizes), free)
    # The new edges first, then the leftover pieces of split edges for the changes still
    # free (most candidates fail on their new edges: their pieces need no check).
    _and_edges_free(space, ok, [(c.points[:-1], c.points[1:]) for c in changes])
    _and_edges_free(space, ok, [_leftovers(path, cum, c) for c in changes])
    return [c for c, good in zip(changes, ok.tolist(), strict=True) if good]


def _and_edges_free(
    space: PathSpace, ok: np.ndarray, edges_of: list[tuple[np.ndarray, np.ndarray]]
) -> None:
    """``ok[k]`` cleared where an edge ``edges_of[k]`` (a (m, dof), b (m, dof)) is not free;
    the edges of changes already not ok are not checked."""
    owner = np.concatenate([np.full(len(a), k) for k, (a, _) in enumerate(edges_of)])
    live = ok[owner]
    if not live.any():
        return
    a = np.concatenate([a for a, _ in edges_of])[live]
    b = np.concatenate([b for _, b in edges_of])[live]
    free = np.ones(len(owner), dtype=bool)
    free[live] = space.free_edges(a, b)
    np.logical_and.at(ok, owner, free)


def _shortcuts(path: np.ndarray, space: PathSpace, rng: np.random.Generator) -> list[_Change]:
    cum = _cumulative(path, space)
    s1, s2 = _draw_spans(path, cum, rng)
    p1, new1 = _end_points(path, cum, s1, space)
    p2, new2 = _end_points(path, cum, s2, space)
    gain = (s2 - s1) - space.cost(p1, p2)
    changes, states = [], []
    for k in np.flatnonzero(gain > MIN_GAIN).tolist():
        changes.append(
            _Change(float(s1[k]), float(s2[k]), np.stack([p1[k], p2[k]]), float(gain[k]))
        )
        states.append(
            np.stack([p for p, new in ((p1[k], new1[k]), (p2[k], new2[k])) if new])
            if new1[k] or new2[k]
            else np.zeros((0, path.shape[1]))
        )
    return _checked(path, space, changes, states)


def _partial_shortcuts(
    path: np.ndarray, space: PathSpace, rng: np.random.Generator
) -> list[_Change]:
    cum = _cumulative(path, space)
    s1, s2 = _draw_spans(path, cum, rng, PARTIAL_BATCH)
    candidates: list[_Change] = []
    for k in range(PARTIAL_BATCH):
        if s2[k] - s1[k] < MIN_GAIN:
            continue
        group = space.groups[int(rng.integers(len(space.groups)))]
        inner = cum[(cum > s1[k]) & (cum < s2[k])]
        grid = np.linspace(s1[k], s2[k], PARTIAL_POINTS + 2)
        s = np.unique(np.concatenate([[s1[k], s2[k]], inner, grid]))
        points, _ = _end_points(path, cum, s, space)
        t = (s - s[0]) / (s[-1] - s[0])
        moved = points.copy()
        delta = difference(points[0, group], points[-1, group], space.wraps[group])
        moved[:, group] = points[0, group] + t[:, None] * delta
        moved[:, group] = np.where(space.wraps[group], wrap_angle(moved[:, group]), moved[:, group])
        moved[0], moved[-1] = points[0], points[-1]
        gain = (s2[k] - s1[k]) - float(space.lengths(moved).sum())
        if gain > MIN_GAIN:
            candidates.append(_Change(float(s1[k]), float(s2[k]), moved, gain))
    # Every point is checked (the ends too where they are new: simpler, and few).
    return _checked(path, space, candidates, [c.points for c in candidates])


def _cut_corners(path: np.ndarray, space: PathSpace, rng: np.random.Generator) -> list[_Change]:
    if len(path) < 3:
        return []
    cum = _cumulative(path, space)
    first = int(rng.integers(2))
    i = np.arange(1 + first, len(path) - 1, 2)  # corners; alternate ones never share an edge
    s1 = cum[i] - 0.25 * (cum[i] - cum[i - 1])
    s2 = cum[i] + 0.25 * (cum[i + 1] - cum[i])
    p1, p2 = space.point(path, cum, s1), space.point(path, cum, s2)
    gain = (s2 - s1) - np.atleast_1d(distance(p1, p2, space.weights, space.wraps))
    keep = np.flatnonzero(gain > MIN_GAIN).tolist()
    changes = [
        _Change(float(s1[k]), float(s2[k]), np.stack([p1[k], p2[k]]), float(gain[k])) for k in keep
    ]
    return _checked(path, space, changes, [c.points for c in changes])


def _reach(cum: np.ndarray, change: _Change) -> tuple[float, float]:
    """The arc lengths a change affects: as far as the waypoints it joins (:func:`_leftovers`)."""
    lo = change.s1 if change.s1 in cum else cum[_segment_of(cum, change.s1)]
    hi = change.s2 if change.s2 in cum else cum[_segment_of(cum, change.s2) + 1]
    return float(lo), float(hi)


def _compatible(
    cum: np.ndarray, changes: list[_Change], space: PathSpace | None = None
) -> list[int]:
    """Indices of changes that do not overlap, chosen greedily by gain (per metric length of
    new edges to check, given ``space``), best first: two changes inside one edge never meet
    on an edge that neither checked."""

    def worth(k: int) -> float:
        if space is None:
            return changes[k].gain
        return changes[k].gain / max(float(space.lengths(changes[k].points).sum()), 1e-9)

    chosen: list[tuple[float, float, int]] = []
    for k in sorted(range(len(changes)), key=lambda k: -worth(k)):
        lo, hi = _reach(cum, changes[k])
        if all(hi <= c_lo or lo >= c_hi for c_lo, c_hi, _ in chosen):
            chosen.append((lo, hi, k))
    return [k for _, _, k in chosen]


def _apply(path: np.ndarray, space: PathSpace, changes: list[_Change]) -> tuple[np.ndarray, int]:
    """The path with the (checked, non-overlapping) changes applied."""
    cum = _cumulative(path, space)
    chosen = [changes[k] for k in _compatible(cum, changes)]  # by gain: all were checked
    if not chosen:
        return path, 0
    pieces = []
    cursor = -np.inf  # waypoints with arc length above this are still to be copied
    for change in sorted(chosen, key=lambda c: c.s1):
        pieces.append(path[(cum > cursor) & (cum < change.s1)])
        pieces.append(change.points)
        cursor = change.s2
    pieces.append(path[cum > cursor])
    return np.concatenate(pieces), len(chosen)


def _without_repeats(path: np.ndarray) -> np.ndarray:
    """Drop interior waypoints equal to the one before (zero-length segments): exactly equal,
    so that the edge left is one that was checked."""
    if len(path) < 3:
        return path
    same = np.all(path[1:] == path[:-1], axis=1)
    keep = np.concatenate([[True], ~same[:-1], [True]])
    return path[keep]
