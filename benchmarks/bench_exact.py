"""Measure the exact baseline (method ``milp``): time to proven optimality, the largest size
proven within the limit, and the certified gap on Table 1 cases 3-5 when warm-started.

Run: ``python benchmarks/bench_exact.py [--time-limit 60] [--seeds 0,1,2] [--threads 2]``.
Prints measured numbers only; timings depend on the machine and on whatever else runs on it.
"""

from __future__ import annotations

import argparse
import platform
import time

import highspy

from mrta_opt import paper_case, uniform
from mrta_opt.blocks.exact import lower_bound
from mrta_opt.core.result import Result
from mrta_opt.methods.registry import solve


def _row(label: str, res: Result, wall: float) -> str:
    gap = f"{100 * res.gap:.3f}%" if res.gap is not None else "-"
    cost = f"{res.cost:.2f}" if res.cost is not None else "-"
    lb = f"{res.lower_bound:.2f}" if res.lower_bound is not None else "-"
    return (f"{label:<22} {res.status.value:<11} {cost:>10} {lb:>10} {gap:>8} {wall:>8.2f}s "
            f"nodes={res.info.get('nodes')} rounds={res.info.get('mip_rounds')} "
            f"cuts={res.info.get('cuts')} flow={res.info.get('flow')}")


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    p.add_argument("--time-limit", type=float, default=60.0)
    p.add_argument("--seeds", default="0,1,2")
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--warm-limit", type=float, default=20.0,
                   help="seconds per warm-start candidate (clustered-ls, ortools), cases 3-5")
    p.add_argument("--skip-ladder", action="store_true")
    a = p.parse_args(argv)
    seeds = [int(s) for s in a.seeds.split(",")]
    tl = a.time_limit
    print(f"# bench_exact: time limit {tl:g} s, threads {a.threads}, HiGHS "
          f"{highspy.Highs().version()}, Python {platform.python_version()}")
    header = f"{'instance':<22} {'status':<11} {'cost':>10} {'bound':>10} {'gap':>8} {'time':>9}"

    print("\n## time to proven optimality (default cap L_t = ceil(1.5 N_t / N_a), open routes)")
    print(header)
    for n_t, n_a in [(20, 4), (30, 5), (40, 6), (50, 8)]:
        times = []
        for seed in seeds:
            inst = uniform(n_t, n_a, seed)
            t0 = time.perf_counter()
            res = solve(inst, "milp", time_limit=tl, threads=a.threads, seed=seed)
            wall = time.perf_counter() - t0
            print(_row(f"{n_t}/{n_a} seed {seed}", res, wall), flush=True)
            times.append(wall if res.status.value == "optimal" else float("inf"))
        proven = sum(t < float("inf") for t in times)
        print(f"  -> {n_t}/{n_a}: proven {proven}/{len(seeds)}, max time {max(times):.2f}s")

    if not a.skip_ladder:
        print(f"\n## largest size proven within {tl:g} s (seed 0, stop at the first failure)")
        print(header)
        largest = None
        for n_t, n_a in [(60, 8), (70, 9), (80, 10), (90, 10), (100, 10)]:
            inst = uniform(n_t, n_a, 0)
            t0 = time.perf_counter()
            res = solve(inst, "milp", time_limit=tl, threads=a.threads)
            wall = time.perf_counter() - t0
            print(_row(f"{n_t}/{n_a} seed 0", res, wall), flush=True)
            if res.status.value != "optimal":
                break
            largest = (n_t, n_a)
        print(f"  -> largest proven: {largest}")

    print(f"\n## Table 1 cases 3-5 (seed 0), warm-started, {tl:g} s: certified gap")
    print(header + "  warm-start")
    for case in (3, 4, 5):
        inst = paper_case(case, 0)
        t0 = time.perf_counter()
        lp = lower_bound(inst, time_limit=min(tl, 30.0), threads=a.threads)
        lp_s = time.perf_counter() - t0
        near = solve(inst, "nearest")
        warm, source = near, "nearest"
        for method in ("clustered-ls", "ortools"):
            try:
                other = solve(inst, method, time_limit=a.warm_limit)
            except Exception as exc:  # another team's method; fall back, and say so
                print(f"  ({method} failed: {type(exc).__name__}: {exc})")
                continue
            print(f"  warm-start candidate {method}: {other.cost:.2f}")
            if other.cost is not None and warm.cost is not None and other.cost < warm.cost:
                warm, source = other, method
        wc = warm.cost if warm.cost is not None else float("nan")
        for flow in ("auto", "late"):  # the default ("off" when warm-started), and the other
            t0 = time.perf_counter()
            res = solve(inst, "milp", time_limit=tl, threads=a.threads, warm_start=warm.solution,
                        flow=flow, engine="highs")
            wall = time.perf_counter() - t0
            print(_row(f"case {case} flow={flow}", res, wall) + f"  {source} {wc:.2f}",
                  flush=True)
        print(f"  lower_bound() alone: {lp:.2f} in {lp_s:.2f}s; "
              f"gap of the warm start to it {100 * (wc - lp) / lp:.2f}%")


if __name__ == "__main__":
    main()
