"""Method ``assignment``: the paper's equations 3-5 exactly as written, in cvxpy, solved by HiGHS.

    minimise   sum_ij c_ij x_ij          (eq. 3; c_ij = distance from robot i's start to task j)
    subject to sum_i x_ij = 1  for all j (eq. 4; every task done once)
               sum_j x_ij <= L_t for all i (eq. 5; the cap)
               x_ij in {0, 1}

On an instance with fleet fields the assignment also keeps each robot's own cap, its capacity
(the load of its tasks, linear in ``x``) and its skills (:func:`limit_constraints`); the clock
fields and end points are refused by its spec.

What it is not: it ignores the order of visits, so its objective is neither the total path
length nor a bound on it (a robot's path to its tasks is not the sum of its star distances).
``lower_bound`` is therefore ``None``; the objective is in ``info["assignment_objective"]``.
So that the Solution has a path cost, each robot's tasks are ordered by nearest neighbour from
its start (always the closest unvisited task of its own set next); ``evaluate()`` prices that.
"""

from __future__ import annotations

import math
import os
import time
import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from mrta_opt.blocks.exact.highs import no_banner, threads_for, unit_scale
from mrta_opt.blocks.exact.options import AssignmentOptions
from mrta_opt.core.errors import InputError
from mrta_opt.core.instance import Instance
from mrta_opt.core.result import Info, Result
from mrta_opt.core.seeds import HIGHS_SEED_LIMIT, native_seed
from mrta_opt.core.solution import Solution, evaluate
from mrta_opt.core.status import Status, from_highs

__all__ = ["AssignmentInfo", "AssignmentOptions", "assign_within_limits", "limit_constraints",
           "nearest_neighbour_order", "run_assignment"]


def limit_constraints(instance: Instance, x: Any) -> list[Any]:
    """The fleet's limits on an assignment ``x`` (a cvxpy ``(N_a, N_t)`` variable, ``x_ij = 1``
    when robot ``i`` does task ``j``), each linear in ``x``: robot ``i`` does at most its cap
    (the smaller of ``L_t`` and its ``max_tasks``), loads at most its capacity per dimension
    (``sum_j d_jk x_ij <= Q_ik``), and no task whose skills it lacks (``x_ij = 0``)."""
    import cvxpy as cp

    fleet = instance.fleet
    n_a, n_t = instance.n_robots, instance.n_tasks
    rows = [cp.sum(x, axis=1) <= np.asarray(fleet.cap, dtype=np.float64)]
    for d in range(fleet.dims):
        q = fleet.capacity[:, d]
        limited = np.flatnonzero(np.isfinite(q))
        if limited.size:
            rows.append(x[limited, :] @ fleet.demand[:, d] <= q[limited])
    unable = np.array([[not fleet.needs[j] <= fleet.has[i] for j in range(n_t)]
                       for i in range(n_a)], dtype=np.float64).reshape(n_a, n_t)
    if unable.any():
        rows.append(cp.sum(cp.multiply(unable, x)) == 0)
    return rows


def assign_within_limits(instance: Instance, cost: NDArray[np.float64], *,
                         deadline: float | None, seed: int = 0, threads: int = 1
                         ) -> NDArray[np.int64] | None:
    """The robot of each task minimising ``sum cost[i, j] x_ij`` within the fleet's limits
    (:func:`limit_constraints`; every task once), or ``None`` when HiGHS finds no such
    assignment within the deadline or the one it finds breaks a limit by its tolerance."""
    import cvxpy as cp

    n_a, n_t = instance.n_robots, instance.n_tasks
    x = cp.Variable((n_a, n_t), boolean=True)
    prob = cp.Problem(cp.Minimize(cp.sum(cp.multiply(cost, x))),
                      [cp.sum(x, axis=0) == 1, *limit_constraints(instance, x)])
    opts: dict[str, Any] = {"random_seed": native_seed(seed, HIGHS_SEED_LIMIT),
                            "threads": threads_for(threads)}
    if deadline is not None:
        opts["time_limit"] = max(deadline - time.perf_counter(), 1e-3)
    try:
        with no_banner(), warnings.catch_warnings():
            warnings.simplefilter("ignore")
            prob.solve(solver=cp.HIGHS, **opts)
    except (cp.error.SolverError, ValueError):
        return None
    if x.value is None:
        return None
    xi = np.round(np.asarray(x.value, dtype=np.float64))
    if not np.all(xi.sum(axis=0) == 1):
        return None
    owner = xi.argmax(axis=0).astype(np.int64)
    routes = [np.flatnonzero(owner == i).tolist() for i in range(n_a)]
    return owner if evaluate(instance, Solution(routes)).feasible else None


def nearest_neighbour_order(instance: Instance, robot: int, tasks: NDArray[np.int64]) -> list[int]:
    """Order ``tasks`` for ``robot``: from its start, always the nearest task not yet visited."""
    left = [int(t) for t in tasks]
    order: list[int] = []
    d = instance.robot_task[robot]
    while left:
        k = min(range(len(left)), key=lambda a: (d[left[a]], left[a]))
        t = left.pop(k)
        order.append(t)
        d = instance.task_task[t]
    return order


@dataclass(frozen=True)
class AssignmentInfo(Info):
    """The ``assignment`` method's own facts (``Result.info``).

    Attributes
    ----------
    assignment_objective
        Eqs. 3-5's objective at the routes' assignment (star distances), or ``None``.
    assignment_status
        The assignment model's own status (the result's is ``feasible`` at best).
    assignment_bound
        HiGHS' bound on eqs. 3-5's optimum, or ``None``.
    assignment_gap
        HiGHS' MIP gap of eqs. 3-5 (not :attr:`Result.gap`, which this method never has).
    nodes, mip_rel_gap, threads
        Branch-and-bound nodes, and the settings used.
    cvxpy_status, solver_error, solver_warnings
        What cvxpy said, the solver's exception if it raised, and its warnings.
    model_file
        Where ``write_model`` wrote the model, else ``None``.
    model, note, ordering
        What the model is, why its objective is no bound, and how the routes are ordered.
    """

    assignment_objective: float | None
    assignment_status: str
    assignment_bound: float | None
    assignment_gap: float | None
    nodes: int
    mip_rel_gap: float
    threads: int
    cvxpy_status: str
    solver_error: str | None
    solver_warnings: list[str]
    model_file: str | None = None
    model: str = "assignment (eqs. 3-5)"
    note: str = "objective of eqs. 3-5 (star distances); not the path cost, not a bound on it"
    ordering: str = "nearest neighbour from the robot's start"


def run_assignment(instance: Instance, options: AssignmentOptions, *, seed: int = 0,
                   deadline: float | None = None, n_jobs: int = 1) -> Result:
    """Method ``assignment``: eqs. 3-5 (the star-distance assignment), routes by nearest neighbour.

    Parameters
    ----------
    instance
        The problem, with at least one task (:func:`mrta_opt.solve` answers an instance without
        tasks itself; cvxpy cannot build a zero-size variable); ``return_to_start`` only changes
        how evaluate() prices the routes.
    options
        Parsed by :class:`~mrta_opt.blocks.exact.options.AssignmentOptions`: ``mip_rel_gap``,
        ``threads``, ``mip_max_nodes``, ``write_model`` (``.mps``/``.lp``, written by HiGHS
        itself during the solve through its ``write_model_to_file`` option).
    seed
        HiGHS ``random_seed``.
    deadline
        The ``time.perf_counter()`` reading HiGHS stops at, or ``None``.
    n_jobs
        Default for ``threads``.

    Returns
    -------
    Result
        ``lower_bound=None`` always (the assignment objective bounds nothing about paths);
        ``info`` an :class:`AssignmentInfo`: ``assignment_objective``, ``assignment_gap``
        (HiGHS' MIP gap of eqs. 3-5), ``nodes``, ``mip_rel_gap``, ``ordering`` and more.

    Notes
    -----
    No warm start is taken (:func:`mrta_opt.solve` refuses one for this method): the model is
    an LP with an integral optimum (the constraint matrix is totally unimodular), so HiGHS needs
    no incumbent.
    """
    import cvxpy as cp

    t0 = time.perf_counter()
    threads = options.thread_count(n_jobs)
    n_a, n_t, cap = instance.n_robots, instance.n_tasks, instance.cap
    c = np.asarray(instance.robot_task)
    scale = unit_scale(instance)  # exact power of two: HiGHS' absolute tolerances stay meaningful
    x = cp.Variable((n_a, n_t), boolean=True)
    constraints = [cp.sum(x, axis=0) == 1]
    if instance.fields_used:
        constraints += limit_constraints(instance, x)
    elif instance.max_tasks_per_robot is not None:
        constraints.append(cp.sum(x, axis=1) <= cap)
    prob = cp.Problem(cp.Minimize(cp.sum(cp.multiply(c * scale, x))), constraints)
    highs_options: dict[str, Any] = {"mip_rel_gap": options.mip_rel_gap,
                                     "random_seed": native_seed(seed, HIGHS_SEED_LIMIT),
                                     "threads": threads_for(threads)}
    if deadline is not None:
        highs_options["time_limit"] = max(deadline - time.perf_counter(), 1e-3)
    if options.mip_max_nodes is not None:
        highs_options["mip_max_nodes"] = options.mip_max_nodes
    if options.write_model is not None:
        highs_options["write_model_file"] = options.write_model
        highs_options["write_model_to_file"] = True
    t1 = time.perf_counter()
    solver_error = None
    try:
        with no_banner(), warnings.catch_warnings(record=True) as caught:
            # cvxpy warns "Solution may be inaccurate" on a time limit without an incumbent;
            # the status below says what happened, and the warning goes into info instead
            warnings.simplefilter("always")
            prob.solve(solver=cp.HIGHS, **highs_options)
    except (cp.error.SolverError, ValueError) as e:
        # cvxpy raises on HiGHS statuses it does not map (UNKNOWN, model errors): no solution
        solver_error = f"{type(e).__name__}: {e}"
    solve_s = time.perf_counter() - t1
    # cvxpy's HiGHS interface puts the HighsInfo object here (typed as a dict in cvxpy)
    stats: Any = prob.solver_stats.extra_stats if prob.solver_stats is not None else None
    # cvxpy reports "user_limit" with an all-zero x when no incumbent exists: trust HiGHS's own
    # primal solution status, then check the vector ourselves (docs/RELIABILITY.md section 1)
    valid = (solver_error is None and stats is not None
             and int(getattr(stats, "primal_solution_status", 0)) == 2)
    text = {"optimal": "Optimal", "infeasible": "Infeasible"}.get(str(prob.status),
                                                                  str(prob.status))
    model_status = from_highs(text, valid)
    # the file's cost is the routing cost of these routes, which eqs. 3-5 do not optimise: the
    # solution is only feasible for the routing problem, whatever the assignment model's status
    status = Status.FEASIBLE if model_status is Status.OPTIMAL else model_status
    solution = None
    objective = None
    if status.has_solution and x.value is not None:
        xv = np.asarray(x.value, dtype=np.float64)
        xi = np.round(xv)
        caps = instance.fleet.cap if instance.fields_used else cap
        ok = (np.abs(xv - xi).max(initial=0.0) <= 1e-6 and np.all(xi.sum(axis=0) == 1)
              and np.all(xi.sum(axis=1) <= caps) and np.all((xi == 0) | (xi == 1)))
        if ok:
            routes = [nearest_neighbour_order(instance, i, np.flatnonzero(xi[i]))
                      for i in range(n_a)]
            # the loads' rows hold within HiGHS' tolerance; the check decides
            if not instance.fields_used or evaluate(instance, Solution(routes)).feasible:
                solution = Solution(routes)
                objective = float(math.fsum((c * xi).ravel()))
    if solution is None and status.has_solution:
        status = Status.NO_SOLUTION
    gap = float(stats.mip_gap) if stats is not None and math.isfinite(stats.mip_gap) else None
    nodes = int(stats.mip_node_count) if stats is not None else 0
    if options.write_model is not None and not os.path.isfile(options.write_model):
        # HiGHS writes it during the solve and reports nothing if it cannot: look for it (the
        # path was checked before the solve, so this is a disk that failed meanwhile)
        raise InputError("write_model", f"is {options.write_model!r}; HiGHS did not write the "
                                        "model there")
    info = AssignmentInfo(
        assignment_objective=objective, assignment_status=model_status.value,
        assignment_bound=(float(stats.mip_dual_bound) / scale if stats is not None
                          and math.isfinite(stats.mip_dual_bound) else None),
        assignment_gap=gap, nodes=max(nodes, 0), mip_rel_gap=options.mip_rel_gap,
        threads=threads, cvxpy_status=str(prob.status), solver_error=solver_error,
        solver_warnings=sorted({str(w.message) for w in caught}),
        model_file=options.write_model)
    return Result("assignment", status, solution, lower_bound=None,
                  runtime_s=time.perf_counter() - t0, stage_times={"solve": solve_s},
                  info=info)
