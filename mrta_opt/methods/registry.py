"""The method registry and the one entry point, :func:`solve`, that checks every answer.

A method is a function ``fn(instance, *, seed, time_limit, n_jobs, warm_start, **options)``
returning a :class:`~mrta_opt.core.result.Result` whose ``cost`` may be left empty: :func:`solve`
runs the independent check (:func:`~mrta_opt.core.solution.evaluate`) and fills it in. Methods are
named by ``"module:function"`` and imported on first use, so the command line stays quick.
"""

from __future__ import annotations

import importlib
import importlib.util
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import replace
from typing import Any

from mrta_opt.core import interrupt
from mrta_opt.core.errors import CheckFailedError, InputError
from mrta_opt.core.instance import Instance
from mrta_opt.core.result import Result
from mrta_opt.core.solution import Solution, evaluate
from mrta_opt.core.status import OPTIMAL_GAP, Status, proves_optimal
from mrta_opt.core.workers import check_n_jobs

__all__ = ["METHODS", "available_methods", "check_result", "get_method", "register", "solve"]

MethodFn = Callable[..., Result]

#: Registry name -> "module:function". Later methods add a line here.
METHODS: dict[str, str] = {
    "nearest": "mrta_opt.blocks.constructive:solve_nearest",
    "assignment": "mrta_opt.blocks.exact:solve_assignment",
    "milp": "mrta_opt.blocks.exact:solve_milp",
    "clustered-ga": "mrta_opt.methods.clustered_ga:solve_clustered_ga",
    "ga": "mrta_opt.methods.ga:solve_ga",
    "ortools": "mrta_opt.methods.ortools:solve_ortools",
    "clustered-ls": "mrta_opt.methods.clustered_ls:solve_clustered_ls",
    "mmp": "mrta_opt.methods.mmp:solve_mmp",
    "clustered-mmp": "mrta_opt.methods.mmp:solve_clustered_mmp",
}

#: Methods that have no use for a starting solution: given one, they say so instead of
#: silently ignoring it.
NO_WARM_START = frozenset({"nearest", "assignment", "mmp", "clustered-mmp"})

_LOADED: dict[str, MethodFn] = {}


def register(name: str, fn: MethodFn) -> None:
    """Add a method under ``name`` (a user's own heuristic, say); it then works everywhere."""
    _LOADED[name] = fn
    METHODS[name] = f"{fn.__module__}:{fn.__qualname__}"


def _module_exists(target: str) -> bool:
    module = target.split(":", 1)[0]
    try:
        return importlib.util.find_spec(module) is not None
    except ModuleNotFoundError:
        return False


def available_methods() -> list[str]:
    """Names of the registered methods whose code is installed."""
    return [name for name, target in METHODS.items() if name in _LOADED or _module_exists(target)]


def get_method(name: str) -> MethodFn:
    """Look a method up by name, importing it on first use."""
    if not isinstance(name, str):
        raise InputError("method", f"is {name!r:.60}; expected a method name, one of "
                                   f"{available_methods()}")
    if name in _LOADED:
        return _LOADED[name]
    if name not in METHODS or not _module_exists(METHODS[name]):
        raise InputError("method", f"is {name!r}; expected one of {available_methods()}")
    module, func = METHODS[name].split(":", 1)
    fn: MethodFn = getattr(importlib.import_module(module), func)
    _LOADED[name] = fn
    return fn


def check_result(instance: Instance, result: Result) -> Result:
    """Run the independent check on ``result`` and return it with cost and makespan filled in.

    A status ``optimal`` whose lower bound does not prove the checked cost within
    :data:`~mrta_opt.core.status.OPTIMAL_GAP` becomes ``feasible``; ``info`` then says so
    (``claimed_status``, ``status_note``).

    Raises
    ------
    CheckFailedError
        If the solution is infeasible, if the status and the presence of a solution disagree,
        or if a claimed lower bound exceeds the solution's own cost.
    """
    if result.status.has_solution != (result.solution is not None):
        raise CheckFailedError(
            f"{result.method}: status {result.status.value} with "
            f"{'a' if result.solution is not None else 'no'} solution"
        )
    if result.solution is None:
        return replace(result, cost=None, makespan=None, checked=False)
    ev = evaluate(instance, result.solution)
    if not ev.feasible:
        raise CheckFailedError(f"{result.method} returned an infeasible solution: {ev.reason}")
    lb = result.lower_bound
    # relative, plus rounding in the instance's own units: an absolute 1e-6 let a bound pass
    # that was far above the cost on a micro-scale box
    tol = 1e-9 * instance.extent
    if lb is not None and lb > ev.cost + 1e-6 * abs(ev.cost) + tol:
        raise CheckFailedError(
            f"{result.method}: lower bound {lb} exceeds its own solution's cost {ev.cost}"
        )
    status, info = result.status, result.info
    if status is Status.OPTIMAL and not proves_optimal(ev.cost, lb, tol):
        # 'optimal' has one meaning (status.OPTIMAL_GAP), whatever mip_rel_gap the user set
        gap = (ev.cost - lb) / abs(ev.cost) if lb is not None and ev.cost else None
        status = Status.FEASIBLE
        info = {**info, "claimed_status": Status.OPTIMAL.value,
                "status_note": (f"not proven within {OPTIMAL_GAP:g} (gap "
                                f"{'unknown' if gap is None else f'{gap:.3g}'}); optimal means "
                                f"a bound within {OPTIMAL_GAP:g} of the cost")}
    return replace(result, status=status, info=info, cost=ev.cost, makespan=ev.makespan,
                   checked=True)


def solve(
    instance: Instance,
    method: str,
    *,
    seed: int = 0,
    time_limit: float | None = None,
    n_jobs: int = 1,
    warm_start: Solution | Sequence[Sequence[int]] | None = None,
    **options: Any,
) -> Result:
    """Solve ``instance`` with a registered method and check the answer independently.

    Parameters
    ----------
    instance
        The problem.
    method
        A name from :func:`available_methods`.
    seed
        Seed for every random choice the method makes.
    time_limit
        Seconds, or ``None`` for the method's own default.
    n_jobs
        Parallel workers where the method has any; results do not depend on it.
    warm_start
        A starting solution (a :class:`Solution` or plain lists of routes), for methods that
        take one.
    **options
        Method-specific options.

    Returns
    -------
    Result
        With ``checked=True`` whenever it carries a solution.

    Notes
    -----
    A stop request (:mod:`mrta_opt.core.interrupt`: Ctrl-C or SIGTERM under the command line, or
    :func:`mrta_opt.core.interrupt.request`) makes every method return its best solution so far
    within about a second; the result is checked as usual and ``info["interrupted"]`` is true.
    """
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise InputError("seed", f"is {seed!r}; expected a whole number >= 0")
    if not isinstance(instance, Instance):
        raise InputError("instance", f"is a {type(instance).__name__}; expected an Instance")
    if time_limit is not None and (isinstance(time_limit, bool) or not (
        isinstance(time_limit, int | float) and math.isfinite(time_limit) and time_limit > 0
    )):
        raise InputError("time_limit", f"is {time_limit!r}; expected a positive number of seconds")
    check_n_jobs(n_jobs)
    fn = get_method(method)
    if warm_start is not None and method in NO_WARM_START:
        takes = sorted(set(METHODS) - NO_WARM_START)
        raise InputError("warm_start", f"is given, but method {method!r} does not use one; "
                                       f"methods that do: {takes}")
    if warm_start is not None:
        if not isinstance(warm_start, Solution):
            warm_start = Solution(warm_start)  # plain lists of routes; InputError if malformed
        ev = evaluate(instance, warm_start)
        if not ev.feasible:
            raise InputError("warm_start", f"is infeasible: {ev.reason}")
    if instance.n_tasks == 0:
        # every method would agree; no solver is asked about an empty model
        empty = Solution([[] for _ in range(instance.n_robots)])
        return check_result(instance, Result(method, Status.OPTIMAL, empty, lower_bound=0.0,
                                             seed=seed))
    t0 = time.perf_counter()
    result = fn(instance, seed=seed, time_limit=time_limit, n_jobs=n_jobs,
                warm_start=warm_start, **options)
    wall = time.perf_counter() - t0
    if result.runtime_s == 0.0:
        result = replace(result, runtime_s=wall)
    if interrupt.requested():
        # every method stops early on a stop request and returns its best so far: say so once,
        # here, for all of them
        result = replace(result, info={**result.info, "interrupted": True})
    return check_result(instance, replace(result, method=method, seed=seed))
