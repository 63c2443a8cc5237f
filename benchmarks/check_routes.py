"""Behaviour unchanged: every method's routes on a fixed set of instances, before and after.

Each row is one method on one instance under a budget that no clock decides (a round or
solution count, a fitted stopping rule, a node limit, or a small model solved to the end), so
the same code gives the same routes on any machine and at any load. ``--write FILE`` records
the routes, cost, status and bound of every row; ``--against FILE`` runs the same rows and
prints each one that differs (routes, status, or cost and bound beyond 1e-9 relative), then
exits 1 if any does. A refactoring that claims "the same routes" runs this on the commit
before it (``--write``) and after it (``--against``).

Run: ``python benchmarks/check_routes.py --write before.json`` then
``python benchmarks/check_routes.py --against before.json [--n-jobs 2]``.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import sys
import time
from collections.abc import Callable
from typing import Any

import numpy as np
from joblib import Parallel, delayed

from mrta_opt import Instance, paper_case, solve, uniform
from mrta_opt.blocks.imitation.scenario import fire_case

Row = tuple[str, Callable[[], Instance], str, dict[str, Any]]


def _matrix_instance(seed: int) -> Instance:
    """A 30-task asymmetric matrix instance (every leg priced from the matrix)."""
    base = uniform(30, 4, seed, return_to_start=True)
    full = base.full_costs()
    rng = np.random.default_rng(seed + 100)
    m = np.array(full) * rng.uniform(1.0, 1.3, size=np.shape(full))
    np.fill_diagonal(m, 0.0)
    return Instance(robots=base.robots, tasks=base.tasks, max_tasks_per_robot=base.cap,
                    return_to_start=True, travel_costs={"matrix": m.tolist()},
                    name=f"matrix30-seed{seed}")


def _instances() -> dict[str, Callable[[], Instance]]:
    out: dict[str, Callable[[], Instance]] = {}
    for case in (1, 2, 3):
        for seed in (0, 1):
            out[f"case{case}-s{seed}"] = lambda c=case, s=seed: paper_case(c, s)
            out[f"case{case}-s{seed}-closed"] = (
                lambda c=case, s=seed: paper_case(c, s, return_to_start=True))
            out[f"case{case}-s{seed}-makespan"] = (
                lambda c=case, s=seed: paper_case(c, s, objective="makespan"))
    out["case2-s0-sum+makespan"] = lambda: paper_case(2, 0, objective="sum+makespan",
                                                      makespan_weight=0.5)
    out["case3-s0-euc2d"] = lambda: paper_case(3, 0).with_(travel_costs="euc_2d")
    out["case3-s0-manhattan"] = lambda: paper_case(3, 0).with_(travel_costs="manhattan")
    out["matrix30-s0"] = lambda: _matrix_instance(0)
    out["case4-s0"] = lambda: paper_case(4, 0)
    out["case5-s0-makespan"] = lambda: paper_case(5, 0, objective="makespan")
    out["u400-s0-makespan"] = lambda: uniform(400, 20, 0, objective="makespan")
    out["u1200-s0"] = lambda: uniform(1200, 40, 0)
    out["fire2-s0"] = lambda: fire_case(2, 0)
    out["u1000-r50-s0-nocap"] = lambda: uniform(1000, 50, 0, max_tasks_per_robot=None)
    out["u300-r20-s0-nocap-makespan"] = lambda: uniform(300, 20, 0, max_tasks_per_robot=None,
                                                        objective="makespan")
    return out


_LS = {"ils_iterations": 150}
_OR = {"solution_limit": 200}


def rows() -> list[Row]:
    inst = _instances()
    small = [k for k in inst if k.startswith(("case1", "case2", "case3", "matrix"))]
    out: list[Row] = []
    for key in small:
        out.append((key, inst[key], "nearest", {}))
        out.append((key, inst[key], "clustered-ga", {}))
        out.append((key, inst[key], "clustered-ls", _LS))
        out.append((key, inst[key], "ortools", _OR))
        if not key.startswith("case3") or "makespan" not in key:
            out.append((key, inst[key], "ga", {"max_iterations": 300}))
        if "makespan" not in key:
            out.append((key, inst[key], "assignment", {}))
    for key in ("case1-s0", "case1-s1", "case1-s0-closed", "case2-s0", "case2-s0-closed",
                "matrix30-s0", "case1-s0-makespan"):
        if "makespan" in key:
            # the makespan model is one HiGHS branch and bound: it refuses an engine option
            out.append((key, inst[key], "milp", {}))
            continue
        out.append((key, inst[key], "milp", {"engine": "highs"}))
        out.append((key, inst[key], "milp", {"engine": "scip"}))
    for key in ("case1-s0", "case2-s1-closed", "case3-s0-euc2d"):
        out.append((key, inst[key], "clustered-ga", {"decomposition": "best"}))
        out.append((key, inst[key], "clustered-ls", {**_LS, "decomposition": "robots"}))
        out.append((key, inst[key], "clustered-ls", {**_LS, "start": "nearest"}))
    for key in ("case4-s0", "case5-s0-makespan", "u400-s0-makespan", "u1200-s0"):
        out.append((key, inst[key], "clustered-ga", {}))
        out.append((key, inst[key], "clustered-ls", _LS))
    out.append(("u1200-s0", inst["u1200-s0"], "clustered-ls", {**_LS, "regions": 2}))
    out.append(("fire2-s0", inst["fire2-s0"], "mmp", {}))
    out.append(("fire2-s0", inst["fire2-s0"], "clustered-mmp", {}))
    # the auctions of issue 27: they stop by themselves, so every row is clock-free
    auction_keys = [*small, "case4-s0", "case5-s0-makespan", "u400-s0-makespan", "u1200-s0",
                    "fire2-s0", "u300-r20-s0-nocap-makespan"]
    for key in auction_keys:
        for m in ("ssi", "psi", "cbba", "hungarian"):
            out.append((key, inst[key], m, {}))
    for key in ("case2-s0", "case3-s1-closed", "case4-s0", "matrix30-s0",
                "u300-r20-s0-nocap-makespan"):
        for graph in ("ring", "line"):
            out.append((key, inst[key], "cbba", {"graph": graph}))
    for key in ("case4-s0", "u300-r20-s0-nocap-makespan"):  # connected at seed 0
        out.append((key, inst[key], "cbba", {"graph": "random:0.4"}))
    out.append(("case2-s0-sum+makespan", inst["case2-s0-sum+makespan"], "ssi", {"rule": "miniave"}))
    out.append(("u1000-r50-s0-nocap", inst["u1000-r50-s0-nocap"], "cbba", {}))
    return out


def _name(key: str, method: str, opts: dict[str, Any]) -> str:
    extra = ",".join(f"{k}={v}" for k, v in sorted(opts.items()))
    return f"{key} {method}" + (f" [{extra}]" if extra else "")


def run_row(row: Row) -> tuple[str, dict[str, Any]]:
    key, make, method, opts = row
    instance = make()
    t = time.perf_counter()
    res = solve(instance, method, seed=0, time_limit=None, **opts)
    routes = res.solution.to_lists() if res.solution is not None else None
    digest = hashlib.sha256(json.dumps(routes).encode()).hexdigest()[:16]
    return _name(key, method, opts), {
        "routes": digest, "status": res.status.value, "cost": res.cost,
        "lower_bound": res.lower_bound, "seconds": round(time.perf_counter() - t, 3)}


def _close(a: float | None, b: float | None) -> bool:
    if a is None or b is None:
        return a is b
    return math.isclose(a, b, rel_tol=1e-9, abs_tol=1e-9)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    group = ap.add_mutually_exclusive_group(required=True)
    group.add_argument("--write", help="record the rows in this JSON file")
    group.add_argument("--against", help="compare the rows with this JSON file")
    ap.add_argument("--n-jobs", type=int, default=2, help="rows run side by side")
    ap.add_argument("--only", default="",
                    help="run only rows whose name contains this (or one of these, "
                         "separated by commas)")
    args = ap.parse_args(argv)
    wanted = args.only.split(",")
    todo = [r for r in rows() if any(w in _name(r[0], r[2], r[3]) for w in wanted)]
    print(f"{len(todo)} rows on {args.n_jobs} workers", flush=True)
    t0 = time.perf_counter()
    done = Parallel(n_jobs=args.n_jobs, verbose=0)(delayed(run_row)(r) for r in todo)
    got = dict(done)
    print(f"{time.perf_counter() - t0:.0f} s", flush=True)
    if args.write:
        with open(args.write, "w") as fh:
            json.dump(got, fh, indent=1, sort_keys=True)
        print(f"wrote {args.write}")
        return 0
    with open(args.against) as fh:
        before = json.load(fh)
    differ = 0
    for name, now in got.items():
        was = before.get(name)
        if was is None:
            print(f"NEW   {name}: {now}")
            continue
        same = (was["routes"] == now["routes"] and was["status"] == now["status"]
                and _close(was["cost"], now["cost"])
                and _close(was["lower_bound"], now["lower_bound"]))
        if not same:
            differ += 1
            print(f"DIFF  {name}:\n   was {was}\n   now {now}")
    print(f"{len(got) - differ} of {len(got)} rows the same")
    return 1 if differ else 0


if __name__ == "__main__":
    sys.exit(main())
