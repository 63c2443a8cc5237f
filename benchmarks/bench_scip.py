"""Ground truth at the paper's scale: the two engines of ``milp``, side by side in one run.

Usage::

    python benchmarks/bench_scip.py                       # Table 1 cases 3-5 x seeds 0-2, TSPs
    python benchmarks/bench_scip.py --cases 3 --seeds 0 --engines scip --limit 60

Rows:

* Table 1 cases (``paper_case``), warm-started from ``clustered-ls`` (seed 0), ``--limit`` s;
* one robot, closed routes, no cap, on public TSP layouts in ``benchmarks/data``: kroA100
  (TSPLIB), xqf131 and qa194 (national TSP collection), the robot at city 1 and the other cities
  as tasks, ``--tsp-limit`` s, no warm start. Distances are mrta_opt's exact float64 ones, so the
  optimum differs from the published one (TSPLIB rounds each edge to an integer); the table
  prints the published value beside ours for scale.

Each row: instance, engine, proven (status ``optimal``: relative gap <= 1e-4), wall time, the
certified gap, the nodes, the cost. Every solution passed ``evaluate`` (``solve`` checks it).
"""

from __future__ import annotations

import argparse
import platform
import sys
import time
from pathlib import Path

import pandas as pd

from mrta_opt import paper_case, solve
from mrta_opt.core.io import read_tsplib

DATA = Path(__file__).parent / "data"
#: Published optima of the TSP layouts (integer TSPLIB metric), for scale only.
PUBLISHED = {"kroA100": 21282, "xqf131": 564, "qa194": 9352}


def _row(name: str, engine: str, res, wall: float, extra: dict) -> dict:  # type: ignore[no-untyped-def]
    return {"instance": name, "engine": engine, "proven": res.status.value == "optimal",
            "time_s": round(wall, 1), "gap_pct": round(100 * (res.gap or 0.0), 4)
            if res.gap is not None else None, "nodes": res.info.get("nodes"),
            "cost": round(res.cost, 3) if res.cost is not None else None, **extra}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--cases", default="3,4,5")
    p.add_argument("--seeds", default="0,1,2")
    p.add_argument("--engines", default="scip,highs")
    p.add_argument("--limit", type=float, default=60.0)
    p.add_argument("--tsp", default="kroA100,xqf131,qa194", help="'' for none")
    p.add_argument("--tsp-limit", type=float, default=30.0)
    p.add_argument("--out", default=None, help="also write the table as CSV")
    a = p.parse_args(argv)
    engines = a.engines.split(",")
    rows = []
    print(f"machine: {platform.processor() or platform.machine()}, {platform.system()}, "
          f"Python {platform.python_version()}; engines {engines}", flush=True)
    for case in [int(c) for c in a.cases.split(",") if c]:
        for seed in [int(s) for s in a.seeds.split(",") if s]:
            inst = paper_case(case, seed=seed)
            warm = solve(inst, "clustered-ls", seed=0)
            for engine in engines:
                t0 = time.perf_counter()
                res = solve(inst, "milp", time_limit=a.limit, warm_start=warm.solution,
                            engine=engine)
                rows.append(_row(f"case{case}-seed{seed}", engine, res,
                                 time.perf_counter() - t0, {"warm_start": round(warm.cost, 3)}))
                print(rows[-1], flush=True)
    for name in [t for t in a.tsp.split(",") if t]:
        inst = read_tsplib(DATA / f"{name}.tsp", return_to_start=True)
        for engine in engines:
            t0 = time.perf_counter()
            res = solve(inst, "milp", time_limit=a.tsp_limit, engine=engine)
            rows.append(_row(name, engine, res, time.perf_counter() - t0,
                             {"published_int_optimum": PUBLISHED.get(name)}))
            print(rows[-1], flush=True)
    table = pd.DataFrame(rows)
    print(table.to_string(index=False))
    if a.out:
        table.to_csv(a.out, index=False)
    return 0


if __name__ == "__main__":
    sys.exit(main())
