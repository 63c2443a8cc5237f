"""The clustered GA (issue 4) on the paper's Table 1 cases: stage times, cost, gap to a bound.

For each case and seed: the three stage times of the paper's Table 2 (clustering, assigning,
algorithm), the end-to-end time, the total cost, and its gap to the best proven lower bound
available (``mrta_opt.blocks.exact.lower_bound``, the LP relaxation with cuts, given
``--bound-time``
seconds; it is a bound on the routing optimum, so the true gap to the optimum is no larger;
``none`` when it found no positive bound in the time).
Then the issue's speed targets: case 5 end to end (< 0.5 s after warm-up), a 10-task cluster
(< 20 ms) and, with ``--large``, 10,000 tasks and 500 robots (< 60 s, < 2 GB).
Timings are wall-clock on a machine shared with other jobs.

Run: ``python benchmarks/bench_pipeline.py [--cases 1,2,3,4,5] [--seeds 0,1,2] [--n-jobs 1]
[--bound-time 5] [--large]``.
"""

from __future__ import annotations

import argparse
import importlib.util
import platform
import resource
import statistics
import time

import numpy as np

from mrta_opt import paper_case, uniform
from mrta_opt.blocks.ga.clustered import solve_route
from mrta_opt.methods.registry import solve


def _bound(inst, seconds):
    if importlib.util.find_spec("mrta_opt.blocks.exact") is None:
        return None
    from mrta_opt.blocks.exact import lower_bound

    try:
        return lower_bound(inst, time_limit=seconds)
    except Exception as exc:  # a bound that fails is reported, not fatal
        print(f"   lower_bound failed on {inst.name}: {exc}")
        return None


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--cases", default="1,2,3,4,5")
    ap.add_argument("--seeds", default="0,1,2")
    ap.add_argument("--n-jobs", type=int, default=1)
    ap.add_argument("--bound-time", type=float, default=5.0, help="seconds per lower bound")
    ap.add_argument("--large", action="store_true", help="also 10,000 tasks x 500 robots")
    args = ap.parse_args(argv)
    cases = [int(c) for c in args.cases.split(",")]
    seeds = [int(s) for s in args.seeds.split(",")]

    t = time.perf_counter()
    solve(paper_case(1, 0), "clustered-ga", seed=0)
    print(f"warm-up (kernel load/compile, case 1): {time.perf_counter() - t:.2f} s")
    print(f"python {platform.python_version()}, n_jobs={args.n_jobs}, "
          f"bound: mrta_opt.blocks.exact.lower_bound with {args.bound_time:g} s")
    print(f"{'case':>4} {'seed':>4} {'tasks':>5} {'robots':>6} {'clust s':>8} {'assign s':>8} "
          f"{'alg s':>7} {'total s':>7} {'cost':>9} {'bound':>9} {'gap %':>6}")
    per_case: dict[int, list[tuple[float, float, float | None]]] = {c: [] for c in cases}
    solved = []
    for case in cases:
        for seed in seeds:
            inst = paper_case(case, seed)
            solved.append((case, seed, inst, solve(inst, "clustered-ga", seed=seed,
                                                   n_jobs=args.n_jobs)))
    # bounds after all the timed solves: HiGHS' threads would otherwise compete with them
    for case, seed, inst, res in solved:
        lb = _bound(inst, args.bound_time)
        gap = 100 * (res.cost - lb) / lb if lb else None
        st = res.stage_times
        print(f"{case:>4} {seed:>4} {inst.n_tasks:>5} {inst.n_robots:>6} "
              f"{st['clustering']:>8.4f} {st['assigning']:>8.4f} {st['algorithm']:>7.4f} "
              f"{res.runtime_s:>7.3f} {res.cost:>9.1f} "
              + (f"{lb:>9.1f} {gap:>6.2f}" if lb else f"{'none':>9} {'n/a':>6}"), flush=True)
        per_case[case].append((res.runtime_s, res.cost, gap))
    print("\nper case (mean over seeds):")
    for case, rows in per_case.items():
        gaps = [g for _, _, g in rows if g is not None]
        print(f"  case {case}: total {statistics.mean(r[0] for r in rows):.3f} s, cost "
              f"{statistics.mean(r[1] for r in rows):.1f}, gap to bound "
              + (f"{statistics.mean(gaps):.2f}%" if gaps else "n/a"))

    if 5 in cases:
        inst = paper_case(5, 0)
        times = []
        for _ in range(5):
            t = time.perf_counter()
            solve(inst, "clustered-ga", seed=0, n_jobs=args.n_jobs)
            times.append(time.perf_counter() - t)
        print(f"\ncase 5 end to end, 5 repeats after warm-up: median {statistics.median(times):.3f}"
              f" s, min {min(times):.3f} s (target < 0.5 s)")

    ms = []
    for s in range(20):
        rng = np.random.default_rng(1000 + s)
        start, pts = rng.uniform(0, 500, 2), rng.uniform(0, 500, (10, 2))
        t = time.perf_counter()
        solve_route(start, pts, np.random.default_rng(s))
        ms.append(1000 * (time.perf_counter() - t))
    print(f"10-task cluster GA (default rule), 20 runs: median {statistics.median(ms):.2f} ms, "
          f"max {max(ms):.2f} ms (target < 20 ms)")

    if args.large:
        inst = uniform(10_000, 500, seed=0)
        t = time.perf_counter()
        res = solve(inst, "clustered-ga", seed=0, n_jobs=max(args.n_jobs, 2))
        wall = time.perf_counter() - t
        rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
        try:  # the pool's workers are still alive: read their current resident sizes
            import psutil

            rss_c = sum(p.memory_info().rss for p in psutil.Process().children(recursive=True))
            rss_c /= 2**20
        except ImportError:
            rss_c = float("nan")
        st = res.stage_times
        print(f"10,000 tasks x 500 robots (n_jobs={max(args.n_jobs, 2)}, {res.info['backend']}): "
              f"{wall:.1f} s (clustering {st['clustering']:.1f}, assigning {st['assigning']:.2f}, "
              f"algorithm {st['algorithm']:.1f}), cost {res.cost:.1f}, peak RSS {rss:.0f} MB main"
              f" + {rss_c:.0f} MB in live workers (target < 60 s, < 2 GB)")


if __name__ == "__main__":
    main()
