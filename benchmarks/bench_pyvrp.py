"""clustered-ls against PyVRP (hybrid genetic search) at equal wall time (issue 15, item 4).

PyVRP solves the same problem modelled as a capacitated VRP: each robot is its own start depot
and its one vehicle; an open route ends at a zero-cost end depot (every leg into it costs 0), a
closed one at its start depot; every task is a client of demand 1; each vehicle's capacity is
the cap ``L_t`` (``instance.cap``). PyVRP wants integers, so the travel costs (the instance's
own, ``Instance.full_costs``) are multiplied by ``--scale`` and rounded (by default 1000, or
less where the instance's extent would pass :data:`MAX_UNITS` integer units: PyVRP's penalties
for overloaded routes start at a fixed size, so on costs in the tens of millions it kept an
infeasible best for 60 s, PyVRP issue #594); PyVRP's routes are then priced by
``mrta_opt.evaluate``, so both columns are float64 costs from the same check.

Instances: ``uniform`` (mrta_opt's generator, N_a = N_t / 20 as in Table 1, default cap) and
real layouts: a national TSP city set from ``benchmarks/data/`` (qa194, uy734, lu980, ca4663),
robots at N / 21 cities drawn at random (so about 20 tasks per robot), the other cities the
tasks, open routes, the default cap, straight-line costs. For each (size, layout, budget, seed)
the two run back to back (A then B), so load on a shared machine falls on both alike:
clustered-ls gets ``time_limit = budget`` (its clustered-ga start takes up to 15% of it when
anytime), PyVRP ``MaxRuntime`` of the budget less the seconds spent building its model.

clustered-ls runs anytime (rounds until the time limit) when it has that mode, otherwise with
``ils_iterations=10000000``, a round budget the time limit always cuts; ``--ls-option
KEY=VALUE`` passes more options.

Run: ``python benchmarks/bench_pyvrp.py [--sizes 200,1000] [--layouts uniform,real]
[--budgets 1,10] [--seeds 0] [--extra 5000:uniform:10]``. Needs ``pip install -e .[bench]``
(PyVRP is not a runtime dependency). Prints size, layout, budget, both costs and the ratio
(clustered-ls / PyVRP: below 1 means clustered-ls is ahead), and both wall times.
``--summarize FILE [FILE ...]`` reads saved outputs and prints, per size, layout kind and
budget, how many runs clustered-ls is ahead, tied or behind in, with the ratios' geometric mean,
its 95% interval and the worst (``--by size,budget`` pools the layouts; ``--per-instance``
counts the runs of one instance once).
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from mrta_opt import uniform
from mrta_opt.core.instance import Instance, default_cap
from mrta_opt.core.io import read_tsplib
from mrta_opt.core.solution import Solution, evaluate
from mrta_opt.methods.registry import solve

DATA = Path(__file__).resolve().parent / "data"
#: The national TSP sets of each size class (benchmarks/data/, sources in benchmarks/README.md)
REAL: dict[int, str] = {200: "qa194", 1000: "lu980", 700: "uy734", 5000: "ca4663"}


def real_instance(name: str, seed: int) -> Instance:
    """The cities of ``benchmarks/data/{name}.tsp``: robots at ``round(N / 21)`` cities drawn by
    ``default_rng(seed)``, tasks at the rest, open routes, the default cap, Euclidean costs."""
    pts = read_tsplib(DATA / f"{name}.tsp").tasks  # one robot at city 1, the rest tasks
    pts = np.vstack([read_tsplib(DATA / f"{name}.tsp").robots, pts])
    rng = np.random.default_rng(seed)
    n_a = max(1, round(len(pts) / 21))
    at = np.zeros(len(pts), dtype=bool)
    at[rng.choice(len(pts), n_a, replace=False)] = True
    n_t = len(pts) - n_a
    return Instance(pts[at], pts[~at], max_tasks_per_robot=default_cap(n_t, n_a),
                    name=f"{name}-seed{seed}")


#: The largest extent (bounding-box diagonal) in PyVRP's integer units the default scale gives
MAX_UNITS = 2_000_000


def auto_scale(instance: Instance) -> float:
    """1000, or ``MAX_UNITS / extent`` where that is smaller (ca4663: about 20)."""
    return min(1000.0, MAX_UNITS / max(instance.extent, 1e-12))


def pyvrp_model(instance: Instance, scale: float = 1000.0) -> Any:
    """The instance as a :class:`pyvrp.ProblemData`: locations are the robots' starts, then
    (for open routes) one zero-cost end depot, then the tasks; vehicle type ``i`` is robot
    ``i`` (one vehicle, capacity ``L_t``, starting at depot ``i``)."""
    from pyvrp import Client, Depot, Location, ProblemData, VehicleType

    n_a, n_t = instance.n_robots, instance.n_tasks
    open_routes = not instance.return_to_start
    n_dep = n_a + int(open_routes)
    full = instance.full_costs()  # starts then tasks, entry [a, b] from a to b
    size = n_dep + n_t
    dist = np.zeros((size, size), dtype=np.int64)
    old = np.r_[np.arange(n_a), np.arange(n_a, n_a + n_t)]
    new = np.r_[np.arange(n_a), np.arange(n_dep, size)]
    dist[np.ix_(new, new)] = np.rint(full[np.ix_(old, old)] * scale).astype(np.int64)
    # the end depot's row and column stay 0: the leg into it is free, and nothing leaves it
    if instance.has_coordinates:
        pts = np.vstack([instance.robots, np.zeros((int(open_routes), 2)), instance.tasks])
    else:
        pts = np.zeros((size, 2))
    locations = [Location(float(x), float(y)) for x, y in pts]
    depots = [Depot(location=i) for i in range(n_dep)]
    clients = [Client(location=n_dep + j, delivery=[1]) for j in range(n_t)]
    cap = instance.cap
    vehicles = [VehicleType(num_available=1, capacity=[cap], start_depot=i,
                            end_depot=n_a if open_routes else i) for i in range(n_a)]
    return ProblemData(locations=locations, clients=clients, depots=depots,
                       vehicle_types=vehicles, distance_matrices=[dist],
                       duration_matrices=[np.zeros_like(dist)])


def pyvrp_routes(instance: Instance, solution: Any) -> list[list[int]]:
    """PyVRP's routes as mrta_opt's: robot ``i``'s route is vehicle type ``i``'s, tasks
    numbered from 0."""
    routes: list[list[int]] = [[] for _ in range(instance.n_robots)]
    for route in solution.routes():
        # a client activity's idx is the client's index, i.e. the task's
        routes[route.vehicle_type()] = [int(a.idx) for a in route if a.is_client()]
    return routes


def run_pyvrp(instance: Instance, seconds: float, seed: int,
              scale: float | None) -> tuple[float, float, bool]:
    """PyVRP for ``seconds`` of wall time in all (model building included): its cost from
    :func:`mrta_opt.evaluate`, the wall time and whether its best solution was feasible."""
    from pyvrp import solve as pyvrp_solve
    from pyvrp.stop import MaxRuntime

    t0 = time.perf_counter()
    data = pyvrp_model(instance, auto_scale(instance) if scale is None else scale)
    left = max(0.05, seconds - (time.perf_counter() - t0))
    res = pyvrp_solve(data, stop=MaxRuntime(left), seed=seed, display=False)
    wall = time.perf_counter() - t0
    ev = evaluate(instance, Solution(pyvrp_routes(instance, res.best)))
    return ev.cost, wall, bool(res.best.is_feasible() and ev.feasible)


def _default_ls_options() -> dict[str, Any]:
    """Nothing when clustered-ls is anytime (``ils_iterations`` may be ``None``: rounds until
    the time limit); otherwise a round budget so large that the time limit always cuts it."""
    from mrta_opt.core.errors import InputError
    from mrta_opt.methods.clustered_ls import ClusteredLSOptions

    try:
        ClusteredLSOptions.parse("clustered-ls", {"ils_iterations": None})
    except InputError:
        return {"ils_iterations": 10_000_000}
    return {}


def _instances(sizes: list[int], layouts: list[str], seed: int) -> list[tuple[int, str,
                                                                            Instance]]:
    out = []
    for n in sizes:
        for layout in layouts:
            if layout == "uniform":
                out.append((n, "uniform", uniform(n, max(1, n // 20), seed)))
            elif n in REAL:
                out.append((n, REAL[n], real_instance(REAL[n], seed)))
    return out


#: What :func:`summarize` can group the runs by.
GROUPS: tuple[str, ...] = ("size", "layout", "budget")


def summarize(paths: list[str], by: tuple[str, ...] = GROUPS, per_instance: bool = False) -> str:
    """One line per group of runs (by size, layout kind and budget, or those of them named in
    ``by``) from the table rows in the files ``paths`` (this script's output): runs, how many
    clustered-ls is ahead, tied (ratio 1.0000) or behind in, the geometric mean ratio with its
    95% interval (Student's t on the log ratios; ``-`` for a single run), the worst ratio, and
    the verdict: ``ahead`` when the interval lies below 1, ``behind`` when above, else
    ``level``. Rows where PyVRP's result was infeasible are left out.

    With ``per_instance``, the runs of one instance (size, layout, seed and budget) count once,
    as their geometric mean ratio, so the interval is about instances (those a new seed would
    draw) rather than about repeated runs of the same few; the count column is then
    ``instances`` (the table is :func:`ratio_table`'s)."""
    bad = [g for g in by if g not in GROUPS]
    if bad or not by:
        raise ValueError(f"by is {by!r}; expected names from {list(GROUPS)}")
    # per group, the ratios of each unit: an instance (per_instance) or a run (a row)
    groups: dict[tuple[object, ...], dict[object, list[float]]] = {}
    n_rows = 0
    for path in paths:
        for line in Path(path).read_text().splitlines():
            cells = [c.strip() for c in line.strip().strip("|").split("|")]
            # a ratio to an infeasible PyVRP result (before auto_scale, on ca4663) compares
            # nothing
            if len(cells) != 9 or not cells[0].isdigit() or "infeasible" in cells[5]:
                continue
            kind = "uniform" if cells[1].startswith("uniform") else "real"
            values = {"size": int(cells[0]), "layout": kind, "budget": float(cells[3])}
            n_rows += 1
            unit = tuple(cells[:4]) if per_instance else n_rows
            groups.setdefault(tuple(values[g] for g in by), {}).setdefault(unit, []).append(
                float(cells[6]))
    rows = {key: [float(np.exp(np.log(r).mean())) for r in units.values()]
            for key, units in groups.items()}
    head = {"size": "size", "layout": "layout", "budget": "budget_s"}
    return ratio_table(rows, [head[g] for g in by], "instances" if per_instance else "runs")


def ratio_table(rows: dict[tuple[Any, ...], list[float]], head: list[str],
                count: str = "runs") -> str:
    """The summary table of ratios (below 1: the first method is ahead), one line per group
    key (its cells under ``head``): how many ratios, ahead, tied (within 5e-5 of 1) and
    behind, the geometric mean with its 95% interval (Student's t on the log ratios; ``-`` for
    a single ratio), the worst, and the verdict (``ahead`` when the interval lies below 1,
    ``behind`` when above, else ``level``). :func:`summarize`'s table, and
    bench_suites.py's."""
    from scipy.stats import t as student

    out = ["| " + " | ".join(head) + f" | {count} | ahead | tied | behind | "
           "geo-mean ratio | 95% interval | worst | verdict |",
           "|---" * (len(head) + 8) + "|"]
    for key, ratios in sorted(rows.items()):
        r = np.array(ratios)
        logs = np.log(r)
        tied = int((np.abs(r - 1.0) < 5e-5).sum())
        ahead = int((r < 1.0 - 5e-5).sum())
        mean = float(logs.mean())
        if len(r) > 1:
            half = float(student.ppf(0.975, len(r) - 1) * logs.std(ddof=1) / np.sqrt(len(r)))
            lo, hi = np.exp(mean - half), np.exp(mean + half)
            interval = f"{lo:.4f}-{hi:.4f}"
            verdict = "ahead" if hi < 1.0 else "behind" if lo > 1.0 else "level"
        else:
            interval, verdict = "-", "ahead" if ahead else "behind" if not tied else "level"
        names = " | ".join(f"{k:g}" if isinstance(k, float) else str(k) for k in key)
        out.append(f"| {names} | {len(r)} | {ahead} | {tied} | {len(r) - ahead - tied} | "
                   f"{np.exp(mean):.4f} | {interval} | {r.max():.4f} | {verdict} |")
    return "\n".join(out)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--sizes", default="200,1000", help="task counts: 200, 1000, 5000")
    p.add_argument("--layouts", default="uniform,real", help="uniform and/or real")
    p.add_argument("--budgets", default="1,10", help="seconds each, e.g. 1,10,60")
    p.add_argument("--seeds", default="0", help="instance and method seeds, e.g. 0,1,2")
    p.add_argument("--extra", default="", help="more runs SIZE:LAYOUT:BUDGET, comma separated")
    p.add_argument("--scale", type=float, default=None,
                   help="PyVRP's integer cost scale (default: auto_scale, 1000 or less)")
    p.add_argument("--ls-option", action="append", default=[],
                   help="clustered-ls option KEY=VALUE (JSON value)")
    p.add_argument("--summarize", nargs="+", metavar="FILE",
                   help="print the summary of saved outputs of this script instead of running")
    p.add_argument("--by", default=",".join(GROUPS),
                   help="with --summarize: group the runs by these of size,layout,budget")
    p.add_argument("--per-instance", action="store_true",
                   help="with --summarize: the runs of one instance count once (their "
                        "geometric mean)")
    args = p.parse_args(argv)
    if args.summarize:
        print(summarize(args.summarize, tuple(args.by.split(",")), args.per_instance))
        return 0
    opts = _default_ls_options()
    for kv in args.ls_option:
        k, v = kv.split("=", 1)
        try:
            opts[k] = json.loads(v)
        except json.JSONDecodeError:
            opts[k] = v
    runs: list[tuple[int, str, float, int]] = [
        (n, lay, float(b), int(s)) for s in args.seeds.split(",")
        for n in (int(x) for x in args.sizes.split(","))
        for lay in args.layouts.split(",") for b in args.budgets.split(",")]
    for item in filter(None, args.extra.split(",")):
        n, lay, b = item.split(":")
        runs += [(int(n), lay, float(b), int(s)) for s in args.seeds.split(",")]
    print(f"# python {platform.python_version()} on {platform.machine()}, "
          f"clustered-ls options {opts}; {' '.join(sys.argv)}", flush=True)
    print("| size | layout | seed | budget_s | clustered-ls | PyVRP | ratio | ls_wall_s | "
          "pyvrp_wall_s |")
    print("|---|---|---|---|---|---|---|---|---|", flush=True)
    # compile the numba kernels first: the first call's compilation is not the method's time
    warm = uniform(60, 3, 99)
    solve(warm, "clustered-ls", seed=0, time_limit=2, **opts)
    run_pyvrp(warm, 0.5, 0, args.scale)
    cache: dict[tuple[int, str, int], tuple[int, str, Instance]] = {}
    for n, lay, budget, seed in runs:
        key = (n, lay, seed)
        if key not in cache:
            found = _instances([n], [lay], seed)
            if not found:
                print(f"| {n} | {lay} | {seed} | {budget:g} | no {lay} layout of this size "
                      f"| | | | |", flush=True)
                continue
            cache[key] = found[0]
        _, name, inst = cache[key]
        t0 = time.perf_counter()
        r = solve(inst, "clustered-ls", seed=seed, time_limit=budget, **opts)
        ls_wall = time.perf_counter() - t0
        assert r.solution is not None
        ls_cost = evaluate(inst, r.solution).cost
        pv_cost, pv_wall, feasible = run_pyvrp(inst, budget, seed, args.scale)
        pv = f"{pv_cost:.1f}" if feasible else f"{pv_cost:.1f} (infeasible)"
        label = f"{name} ({inst.n_tasks}/{inst.n_robots})"
        print(f"| {n} | {label} | {seed} | {budget:g} | {ls_cost:.1f} | {pv} | "
              f"{ls_cost / pv_cost:.4f} | {ls_wall:.1f} | {pv_wall:.1f} |", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
