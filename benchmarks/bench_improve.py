"""clustered-ga vs clustered-ls vs OR-Tools GLS on the paper's Table 1 cases, in one process.

For each case and seed the three methods run one after the other on the same instance (the
method seed is the instance seed). Prints one row per instance and a summary per case against
the targets of issue 8: clustered-ls within 2% of OR-Tools' cost, in at most a tenth of its time,
and case 5 under 1 s. Timings are wall-clock on whatever else the machine is running.

Run: ``python benchmarks/bench_improve.py [--ortools-time 30] [--cases 2,3,4,5] [--seeds 0,1,2]``.
"""

from __future__ import annotations

import argparse
import importlib.util
import platform
import time

import numpy as np

from mrta_opt import paper_case
from mrta_opt.methods.registry import solve

COST_TARGET = 1.02
TIME_TARGET = 0.1
CASE5_SECONDS = 1.0


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--ortools-time", type=float, default=30.0, help="OR-Tools seconds (30)")
    ap.add_argument("--cases", default="2,3,4,5")
    ap.add_argument("--seeds", default="0,1,2")
    args = ap.parse_args(argv)
    cases = [int(c) for c in args.cases.split(",")]
    seeds = [int(s) for s in args.seeds.split(",")]
    have_ortools = importlib.util.find_spec("mrta_opt.methods.ortools") is not None

    # load (or compile) the numba kernels before anything is timed
    t = time.perf_counter()
    solve(paper_case(1, 0), "clustered-ls", seed=0)
    print(f"warm-up (kernel load/compile, case 1): {time.perf_counter() - t:.2f} s")
    print(f"python {platform.python_version()}, OR-Tools GLS {args.ortools_time:g} s"
          + ("" if have_ortools else " (mrta_opt.methods.ortools missing: skipped)"))
    print(f"{'case':>4} {'seed':>4} {'ga cost':>9} {'ls cost':>9} {'ort cost':>9} "
          f"{'ga s':>6} {'ls s':>6} {'ort s':>6} {'ga/ort':>7} {'ls/ort':>7} {'ls/ga':>7} "
          f"{'t ls/ort':>8}")
    rows: dict[int, list[tuple[float, float, float, float]]] = {c: [] for c in cases}
    for case in cases:
        for seed in seeds:
            inst = paper_case(case, seed)
            ga = solve(inst, "clustered-ga", seed=seed)
            ls = solve(inst, "clustered-ls", seed=seed)
            assert ls.cost is not None and ga.cost is not None
            if have_ortools:
                ort = solve(inst, "ortools", seed=seed, time_limit=args.ortools_time)
                oc, ot = float(ort.cost or np.nan), ort.runtime_s
            else:
                oc, ot = float("nan"), float("nan")
            rows[case].append((ls.cost / oc, ls.runtime_s / ot, ls.runtime_s, ga.cost / oc))
            print(f"{case:>4} {seed:>4} {ga.cost:>9.2f} {ls.cost:>9.2f} {oc:>9.2f} "
                  f"{ga.runtime_s:>6.3f} {ls.runtime_s:>6.3f} {ot:>6.2f} {ga.cost / oc:>7.4f} "
                  f"{ls.cost / oc:>7.4f} {ls.cost / ga.cost:>7.4f} {ls.runtime_s / ot:>8.4f}",
                  flush=True)
    print()
    print(f"{'case':>4} {'ga/ort mean':>11} {'ls/ort mean':>11} {'ls/ort max':>10} "
          f"{'t ls/ort max':>12} {'ls s max':>8}  targets (cost <= {COST_TARGET}, "
          f"time <= {TIME_TARGET}, case 5 < {CASE5_SECONDS:g} s)")
    for case in cases:
        a = np.array(rows[case])
        ok = a[:, 0].max() <= COST_TARGET and a[:, 1].max() <= TIME_TARGET
        if case == 5:
            ok = ok and a[:, 2].max() < CASE5_SECONDS
        print(f"{case:>4} {a[:, 3].mean():>11.4f} {a[:, 0].mean():>11.4f} {a[:, 0].max():>10.4f} "
              f"{a[:, 1].max():>12.4f} {a[:, 2].max():>8.3f}  {'met' if ok else 'MISSED'}")


if __name__ == "__main__":
    main()
