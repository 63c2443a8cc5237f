"""The local search split into regions, run side by side, then repaired across the borders.

For instances too big for one search on one core (100,000 tasks), the robots are grouped into
``n_regions`` regions by k-means on their routes' centres (a route's mean task position, its
start when empty), each region's routes are improved on their own sub-instance (its robots and
their tasks only) by :func:`~mrta_opt.blocks.search.localsearch.improve_routes`, possibly in other
processes or on a Dask cluster, and the merged route set gets one more search over everything,
whose first descent repairs what the borders cut (a task next to another region's route can now
move into it) and whose rounds continue from there.

Regions and random streams follow from the seed alone, and the results are merged in region
order, so the routes are the same for any number of workers, local or remote.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from mrta_opt.blocks.search.localsearch import DEFAULT_ROUNDS, LSParams, improve_routes
from mrta_opt.core.instance import Instance
from mrta_opt.core.workers import map_jobs

__all__ = ["RegionJob", "improve_in_regions", "region_of_robots", "run_region"]

@dataclass(frozen=True)
class RegionJob:
    """One region's work, as it travels to a process or a Dask worker.

    Attributes
    ----------
    instance
        The region's sub-instance: its robots and their tasks.
    routes
        Its routes, in the sub-instance's task numbering.
    entropy
        The entropy of its random stream (``SeedSequence(list(entropy))``).
    params
        The search settings.
    seconds
        The seconds it may use; ``None``: no cap. A duration, not a deadline: a
        ``time.perf_counter()`` reading means nothing on another machine, so the job turns it
        into its own deadline when it starts.
    """

    instance: Instance
    routes: list[list[int]]
    entropy: tuple[int, ...]
    params: LSParams
    seconds: float | None


def region_of_robots(instance: Instance, routes: Sequence[Sequence[int]], n_regions: int,
                     seed: int) -> NDArray[np.int64]:
    """The region of each robot: k-means (scikit-learn, ``random_state`` from ``seed``) on the
    routes' centres, weighted by their task counts (an empty route weighs as one task)."""
    from sklearn.cluster import KMeans

    from mrta_opt.core.seeds import SKLEARN_SEED_LIMIT, native_seed

    n_a = instance.n_robots
    if min(n_regions, n_a) <= 1:
        return np.zeros(n_a, dtype=np.int64)
    tasks, starts = instance.tasks, instance.robots
    centres = np.array([tasks[list(r)].mean(axis=0) if len(r) else starts[i]
                        for i, r in enumerate(routes)], dtype=np.float64)
    # no more regions than distinct centres (robots at one depot with empty routes)
    k = min(n_regions, len(np.unique(centres, axis=0)))
    if k <= 1:
        return np.zeros(n_a, dtype=np.int64)
    weight = np.array([max(1, len(r)) for r in routes], dtype=np.float64)
    km = KMeans(n_clusters=k, n_init=3, random_state=native_seed(seed, SKLEARN_SEED_LIMIT))
    labels = km.fit(centres, sample_weight=weight).labels_
    return np.asarray(labels, dtype=np.int64)


def _workers(n_jobs: int, executor: Any) -> int:
    """How many regions run at once: the executor's workers where it says, else ``n_jobs``."""
    from mrta_opt.core.workers import executor_workers, n_workers

    return executor_workers(executor) if executor is not None else n_workers(n_jobs)


def _sub_instance(instance: Instance, robots: NDArray[np.int64],
                  tasks: NDArray[np.int64]) -> Instance:
    """The instance restricted to some robots and tasks, with the same travel costs and the
    same fleet fields (those of its robots and tasks)."""
    cap = instance.max_tasks_per_robot
    common: dict[str, Any] = {"max_tasks_per_robot": cap,
                              "return_to_start": instance.return_to_start}
    if instance.fields_used:
        tf, rf = instance.task_fields.to_dict(), instance.robot_fields.to_dict()
        common["task_fields"] = {k: [v[i] for i in tasks] for k, v in tf.items()} or None
        common["robot_fields"] = {k: [v[i] for i in robots] for k, v in rf.items()} or None
    if isinstance(instance.travel_costs, np.ndarray):
        return Instance(len(robots), len(tasks),
                        travel_costs=instance.node_costs(robots, tasks), **common)
    return Instance(instance.robots[robots], instance.tasks[tasks],
                    travel_costs=instance.metric, **common)


def run_region(job: RegionJob) -> tuple[list[list[int]], dict[str, Any]]:
    """Improve one region's routes (a top-level function, so a process or a Dask worker can
    run it); the routes and :func:`~mrta_opt.blocks.search.localsearch.improve_routes`' counters."""
    import time

    deadline = None if job.seconds is None else time.perf_counter() + job.seconds
    rng = np.random.default_rng(np.random.SeedSequence(list(job.entropy)))
    return improve_routes(job.instance, job.routes, rng, job.params, deadline=deadline)


def improve_in_regions(
    instance: Instance,
    routes: Sequence[Sequence[int]],
    seed: int,
    params: LSParams,
    n_regions: int,
    *,
    n_jobs: int = 1,
    executor: Any = None,
    deadline: float | None = None,
) -> tuple[list[list[int]], dict[str, Any]]:
    """Improve ``routes`` region by region, then over the whole set.

    Parameters
    ----------
    instance
        The problem; it needs coordinates (the regions are drawn on them) unless
        ``n_regions`` is 1.
    routes
        A feasible route set.
    seed
        Fixes the regions and every random stream.
    params
        The search settings. A round budget (``ils_iterations``) is shared out: each region
        gets its share of the rounds by its share of the tasks (rounded up), and the search
        over everything a tenth more (none for a budget of 0); without one (``None``) every
        search runs anytime within its share of the time to ``deadline``, or
        :data:`~mrta_opt.blocks.search.localsearch.DEFAULT_ROUNDS` shared the same way when there is
        no time limit.
    n_regions
        How many regions (at most one per robot); with 1 there is no border to repair, and one
        search runs over everything with ``params``.
    n_jobs, executor
        Where the regions run (:func:`mrta_opt.core.workers.map_jobs`): a local pool of
        ``n_jobs`` processes, or an executor such as a ``dask.distributed.Client``.
    deadline
        A ``time.perf_counter()`` reading by which the whole call ends, a cap (``None``: no
        cap): the regions get 80% of the time left (shared among the waves in which the
        workers run them, each as seconds, :class:`RegionJob`), the repair the rest.

    Returns
    -------
    routes, info
        The improved route set (never costlier than the start) and ``regions``,
        ``region_sizes`` (tasks per region), ``region_rounds`` (rounds each ran) and
        ``repair`` (the final search's counters).
    """
    import time

    start: list[list[int]] = [list(r) for r in routes]
    labels = region_of_robots(instance, start, n_regions, seed)
    k = int(labels.max(initial=0)) + 1
    seconds = None if deadline is None else max(deadline - time.perf_counter(), 0.0)
    if k == 1:
        out, stats = run_region(RegionJob(instance, start, (seed, 3, 0), params, seconds))
        return out, {"regions": 1, "region_sizes": [instance.n_tasks],
                     "region_rounds": [stats["iterations"]], "repair": stats}
    anytime = params.ils_iterations is None and deadline is not None
    total = DEFAULT_ROUNDS if params.ils_iterations is None else params.ils_iterations
    jobs: list[RegionJob] = []
    members: list[tuple[NDArray[np.int64], NDArray[np.int64]]] = []
    # the regions run in waves of as many as there are workers; each wave gets its share of
    # 80% of the time, so the last one ends in time for the repair
    waves = -(-k // max(1, _workers(n_jobs, executor)))
    region_seconds = None if seconds is None else 0.8 * seconds / waves
    for g in range(k):
        robots = np.flatnonzero(labels == g).astype(np.int64)
        tasks = np.array([t for i in robots for t in start[i]], dtype=np.int64)
        if len(tasks) == 0:
            continue
        local = {int(t): j for j, t in enumerate(tasks)}
        sub_routes = [[local[t] for t in start[i]] for i in robots]
        share = params if anytime else replace(
            params, ils_iterations=-(-total * len(tasks) // instance.n_tasks))
        jobs.append(RegionJob(_sub_instance(instance, robots, tasks), sub_routes, (seed, 3, g),
                              share, region_seconds))
        members.append((robots, tasks))
    results = map_jobs(run_region, jobs, n_jobs=n_jobs, executor=executor)
    merged = [list(r) for r in start]
    for (robots, tasks), (out, _) in zip(members, results, strict=True):
        for i, sub in zip(robots, out, strict=True):
            merged[int(i)] = [int(tasks[t]) for t in sub]
    rng = np.random.default_rng(np.random.SeedSequence([seed, 4]))
    repair = params if anytime else replace(params, ils_iterations=-(-total // 10))
    final, stats = improve_routes(instance, merged, rng, repair, deadline=deadline)
    return final, {"regions": k, "region_sizes": [len(t) for _, t in members],
                   "region_rounds": [int(st["iterations"]) for _, st in results],
                   "repair": stats}
