"""Running a bench: one run (:func:`run_one`), and the executors that run them all.

The local executor keeps ``workers`` processes (default: one per core), each pinned to one
thread (numba, OpenMP, BLAS) so that timings compare, each loading a scene once and keeping
it. The parent hands one run at a time to each worker and watches it: a worker that dies
(a crash, an out-of-memory kill) records the run as ``CRASHED``; a run that goes on past its
budget by a margin (:func:`deadline`) has its worker killed and is recorded as ``OVERRAN``; a
run that raises is ``CRASHED`` with the error. In every case the bench goes on, with a fresh
worker where one was lost. Every finished run goes to the store at once.

A run plans, then simplifies its path and times it (as ``hsplan plan`` does), unless the bench
says ``raw`` or ``trajectory: false``. Its planning times (``wall``, ``initial_solution_time``,
the cost trace) are the planner's alone; simplification and timing are recorded apart
(``counters.time_simplify``, ``counters.time_trajectory``), and the run's record keeps both
costs: ``raw_cost``, the planner's own (what the paper's tables compare), and ``final_cost``,
that of the path to execute (the simplified one; equal to ``raw_cost`` when ``raw``).
"""

from __future__ import annotations

import logging
import math
import multiprocessing as mp
import os
import time
import traceback
from collections.abc import Callable, Iterator
from contextlib import contextmanager, suppress
from dataclasses import dataclass, field
from multiprocessing.connection import Connection, wait
from typing import Any

from hsplan._version import __version__
from hsplan.bench.spec import DEFAULT_SIMPLIFY_TIME, BenchSpec, RunKey, run_seed

#: Environment of every worker: one thread each.
ONE_THREAD = {
    "NUMBA_NUM_THREADS": "1",
    "OMP_NUM_THREADS": "1",
    "OPENBLAS_NUM_THREADS": "1",
    "MKL_NUM_THREADS": "1",
}
#: A run may take this factor of its budget plus OVERRUN_SLACK seconds before it overran.
OVERRUN_FACTOR = 1.5
OVERRUN_SLACK = 10.0


def deadline(budget_time: float) -> float:
    """Seconds a run given ``budget_time`` [s] may take before it is stopped as OVERRAN."""
    return OVERRUN_FACTOR * budget_time + OVERRUN_SLACK


@dataclass(frozen=True)
class RunTask:
    """Everything a worker needs for one run (plain data, picklable)."""

    scene: str  #: the scene as the bench names it
    scene_file: str
    label: str
    planner: str
    overrides: dict[str, Any]
    trial: int
    seed: int  #: the planner's seed
    goal_seed: int  #: the scene's goal resolution seed (the same for every run of the scene)
    time: float
    max_samples: int | None
    raw: bool = False  #: no simplification
    simplify_time: float = DEFAULT_SIMPLIFY_TIME  #: [s]
    trajectory: bool = True  #: time the path
    posture: int | None = None  #: index into ``arm`` / the bench's postures of the scene
    arm: tuple[float, ...] | None = None  #: start arm and q_pre (None: the scene's)

    @property
    def key(self) -> RunKey:
        return RunKey(self.scene, self.label, self.trial)

    @property
    def allowance(self) -> float:
        """Seconds the run's limits allow after its scene is loaded: the planning budget and
        the simplification's (timing, which has no limit, is in the overrun slack)."""
        return self.time + (0.0 if self.raw else self.simplify_time)


def tasks(spec: BenchSpec, scene_files: dict[str, str], skip: set[RunKey]) -> list[RunTask]:
    """The runs of ``spec`` not in ``skip``."""
    out = []
    for key in spec.runs():
        if key in skip:
            continue
        entry = spec.entry(key.label)
        posture = spec.posture(key)
        out.append(
            RunTask(
                scene=key.scene,
                scene_file=scene_files[key.scene],
                label=key.label,
                planner=entry.planner,
                overrides=dict(entry.set),
                trial=key.trial,
                seed=run_seed(spec.seed, key),
                goal_seed=spec.seed,
                time=spec.time,
                max_samples=spec.max_samples,
                raw=spec.raw,
                simplify_time=spec.simplify_time,
                trajectory=spec.trajectory,
                posture=posture,
                arm=None if posture is None else tuple(spec.postures[key.scene][posture]),
            )
        )
    return out


_PROBLEMS: dict[tuple[str, int], Any] = {}
#: Seconds a worker may take to load a scene (and, on first use, compile its kernels and build
#: the reachability map) before its run starts.
LOAD_TIMEOUT = 900.0


def run_one(task: RunTask, started: Callable[[], None] | None = None) -> dict[str, Any]:
    """Run one task in this process and return its record (never raises); ``started()`` is
    called once the scene is loaded and the kernels are compiled, when planning begins."""
    t0 = time.perf_counter()
    base = {**_identity(task), "pid": os.getpid()}
    try:
        from hsplan.planning import Budget, PlanStatus, SimplifyOptions, plan
        from hsplan.problem import load_problem
        from hsplan.trajectory.timed import add_trajectory

        cached = (task.scene_file, task.goal_seed)
        if cached not in _PROBLEMS:
            _PROBLEMS[cached] = load_problem(task.scene_file, seed=task.goal_seed)
        problem = _PROBLEMS[cached]
        if task.arm is not None:
            from hsplan.problem import with_arm_posture

            problem = with_arm_posture(problem, task.arm, field=f"postures[{task.posture}]")
        _warm_up()
        if started is not None:
            started()
        budget = Budget(time=task.time, max_samples=task.max_samples)
        simplify = None if task.raw else SimplifyOptions(time=task.simplify_time)
        began = time.perf_counter()
        result = plan(problem, task.planner, budget, task.seed, task.overrides, simplify=simplify)
        # The planning clock, comparable with runs of planners that were never simplified.
        wall = time.perf_counter() - began - result.counters.time_simplify
        if task.trajectory and result.status is PlanStatus.SUCCESS:
            result = add_trajectory(problem, result)
    except Exception as exc:
        return {
            **base,
            "status": "CRASHED",
            "message": f"{type(exc).__name__}: {exc}",
            "traceback": traceback.format_exc(limit=20),
            "wall": time.perf_counter() - t0,
        }
    status = result.status.value
    if wall > deadline(task.time):
        status = "OVERRAN"
    return {
        **base,
        "status": status,
        "message": result.message,
        "wall": wall,
        "initial_solution_time": result.initial_solution_time,
        "raw_cost": result.raw_cost,
        "final_cost": result.final_cost,
        "simplified": simplify is not None and result.status is PlanStatus.SUCCESS,
        "trajectory_duration": (
            result.trajectory.duration if result.trajectory is not None else None
        ),
        "cost_trace": [p.model_dump() for p in result.cost_trace],
        "counters": result.counters.model_dump(),
        "stopped_by": result.stopped_by,
        "stages": [s.model_dump() for s in result.stages] if result.stages else None,
        "path_states": len(result.path.waypoints) if result.path is not None else 0,
        "raw_path_states": len(result.raw_path.waypoints) if result.raw_path is not None else 0,
    }


def _warm_up() -> None:
    """Every planner's compiled kernels, loaded before the run's clock (once per process)."""
    from hsplan.planning.engine.lazyprm import warm_up
    from hsplan.regions.regions import warm_up as warm_up_regions

    warm_up()
    warm_up_regions()


def crashed(task: RunTask, status: str, message: str, wall: float) -> dict[str, Any]:
    """The record of a run whose worker died or overran."""
    return {**_identity(task), "status": status, "message": message, "wall": wall}


def _identity(task: RunTask) -> dict[str, Any]:
    """What every record of a run says about it, whatever became of it."""
    return {
        "scene": task.scene,
        "entry": task.label,
        "planner": task.planner,
        "set": task.overrides,
        "trial": task.trial,
        "posture": task.posture,
        "seed": task.seed,
        "goal_seed": task.goal_seed,
        "budget": {"time": task.time, "max_samples": task.max_samples},
        "hsplan": __version__,
    }


def _worker_main(conn: Connection) -> None:
    """A worker: run each task received, send back its record; stop on None."""
    while True:
        try:
            task = conn.recv()
        except EOFError:
            return
        if task is None:
            return
        record = run_one(task, lambda: conn.send(("started", None)))
        conn.send(("done", record))


@contextmanager
def _one_thread_environment() -> Iterator[None]:
    """Workers inherit the parent's environment when they start: one thread each."""
    saved = {k: os.environ.get(k) for k in ONE_THREAD}
    os.environ.update(ONE_THREAD)
    try:
        yield
    finally:
        for key, value in saved.items():
            if value is None:
                os.environ.pop(key, None)
            else:
                os.environ[key] = value


@dataclass
class _Worker:
    process: Any
    conn: Connection
    task: RunTask | None = None
    since: float = 0.0  #: when the task was given, then when its planning started
    planning: bool = False
    scenes: set[str] = field(default_factory=set)


def run_local(
    todo: list[RunTask],
    workers: int,
    done: Callable[[dict[str, Any]], None],
) -> None:
    """Run ``todo`` on ``workers`` processes, calling ``done(record)`` as each run ends.
    Runs of one scene go to the worker that already loaded it where one is free."""
    context = mp.get_context("spawn")
    pending = list(todo)
    pool: list[_Worker] = []

    def start() -> _Worker:
        parent, child = context.Pipe()
        with _one_thread_environment():
            process = context.Process(target=_worker_main, args=(child,), daemon=True)
            process.start()
        child.close()
        return _Worker(process, parent)

    def give(worker: _Worker) -> None:
        if not pending:
            return
        pick = next((i for i, t in enumerate(pending) if t.scene in worker.scenes), 0)
        task = pending.pop(pick)
        worker.task, worker.since, worker.planning = task, time.perf_counter(), False
        worker.scenes.add(task.scene)
        worker.conn.send(task)

    try:
        for _ in range(max(1, min(workers, len(pending)))):
            worker = start()
            pool.append(worker)
            give(worker)
        while any(w.task is not None for w in pool):
            busy = [w for w in pool if w.task is not None]
            waits = [_limit(w) - (time.perf_counter() - w.since) for w in busy]
            timeout = max(0.0, min(waits)) if waits else None
            ready = wait([w.conn for w in busy] + [w.process.sentinel for w in busy], timeout)
            for worker in busy:
                task = worker.task
                assert task is not None
                wall = time.perf_counter() - worker.since
                record = None
                replace = False
                if worker.conn in ready:
                    try:
                        kind, record = worker.conn.recv()
                    except (EOFError, OSError):
                        kind, record = "done", crashed(task, "CRASHED", _death(worker), wall)
                        replace = True
                    if kind == "started":
                        worker.since, worker.planning = time.perf_counter(), True
                        continue
                elif worker.process.sentinel in ready:
                    record = crashed(task, "CRASHED", _death(worker), wall)
                    replace = True
                elif wall > _limit(worker):
                    worker.process.kill()
                    worker.process.join()
                    phase = "planning" if worker.planning else "loading the scene"
                    message = f"stopped after {wall:.1f} s {phase} (budget {task.time:g} s)"
                    record = crashed(task, "OVERRAN", message, wall)
                    replace = True
                if record is None:
                    continue
                worker.task = None
                done(record)
                if replace:
                    pool.remove(worker)
                    worker.conn.close()
                    if pending:
                        fresh = start()
                        pool.append(fresh)
                        give(fresh)
                else:
                    give(worker)
    finally:
        for worker in pool:
            if worker.process.is_alive():
                with suppress(OSError):
                    worker.conn.send(None)
        for worker in pool:
            worker.process.join(timeout=5)
            if worker.process.is_alive():
                worker.process.kill()
                worker.process.join()


def _limit(worker: _Worker) -> float:
    """Seconds the worker's current phase may take."""
    assert worker.task is not None
    return deadline(worker.task.allowance) if worker.planning else LOAD_TIMEOUT


def _death(worker: _Worker) -> str:
    worker.process.join(timeout=1)
    code = worker.process.exitcode
    if code is not None and code < 0:
        return f"the worker died (signal {-code})"
    return f"the worker died (exit code {code})"


def run_dask(
    todo: list[RunTask], scheduler: str | None, done: Callable[[dict[str, Any]], None]
) -> None:
    """Run ``todo`` on a Dask cluster (``scheduler`` address; None: a LocalCluster on this
    machine), calling ``done(record)`` as each run ends."""
    try:
        from dask.distributed import Client, LocalCluster, as_completed
    except ImportError:
        from hsplan.errors import ConfigError

        raise ConfigError(
            "--executor dask needs the optional extra: pip install 'hsplan[dask]'"
        ) from None
    cluster = None
    if scheduler is None:
        cluster = LocalCluster(
            n_workers=max(1, (os.cpu_count() or 1)),
            threads_per_worker=1,
            processes=True,
            env=ONE_THREAD,
            dashboard_address=None,
            silence_logs=logging.ERROR,
        )
        client = Client(cluster)
    else:
        client = Client(scheduler)
    try:
        futures = {client.submit(run_one, task, pure=False): task for task in todo}
        for future in as_completed(futures):
            task = futures[future]
            try:
                done(future.result())
            except Exception as exc:  # a lost worker
                done(crashed(task, "CRASHED", f"{type(exc).__name__}: {exc}", math.nan))
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
