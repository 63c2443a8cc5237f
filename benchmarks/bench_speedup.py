"""The paper's speedup experiment (Tables 2 and 3, issue 5): clustered GA vs non-clustering GA.

For each Table 1 case and seed, :func:`mrta_opt.experiments.speedup.speedup_experiment` runs the
clustered GA, then the non-clustering GA until its cost reaches the clustered GA's cost or
``--cap`` seconds pass, both in this process. Prints both times and costs, whether the target
was reached, and the speedup (non-clustering time / clustered time; a lower bound, marked ``>=``,
when the cap was hit). Timings are wall-clock on a machine shared with other jobs.

Run: ``python benchmarks/bench_speedup.py [--cases 1,2,3,4,5] [--seeds 0,1,2] [--cap 60]
[--restart-after N]``.
"""

from __future__ import annotations

import argparse
import platform
import statistics
import time

from mrta_opt import paper_case
from mrta_opt.experiments.speedup import speedup_experiment
from mrta_opt.methods.registry import solve


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--cases", default="1,2,3,4,5")
    ap.add_argument("--seeds", default="0,1,2")
    ap.add_argument("--cap", type=float, default=60.0, help="seconds for the non-clustering GA")
    ap.add_argument("--n-jobs", type=int, default=1)
    ap.add_argument("--restart-after", type=int, default=300,
                    help="GA restarts after this many stagnant generations (300; 0: never)")
    args = ap.parse_args(argv)
    cases = [int(c) for c in args.cases.split(",")]
    seeds = [int(s) for s in args.seeds.split(",")]

    t = time.perf_counter()
    solve(paper_case(1, 0), "clustered-ga", seed=0)
    solve(paper_case(1, 0), "ga", seed=0, max_iterations=2)
    print(f"warm-up (kernel load/compile): {time.perf_counter() - t:.2f} s")
    print(f"python {platform.python_version()}, cap {args.cap:g} s, n_jobs={args.n_jobs}, "
          f"restart_after={args.restart_after}")
    print(f"{'case':>4} {'seed':>4} {'clust cost':>10} {'clust s':>8} {'ga cost':>9} {'ga s':>7} "
          f"{'reached':>7} {'speedup':>9} {'ga/clust cost':>13}")
    rows: dict[int, list[dict]] = {c: [] for c in cases}
    for case in cases:
        for seed in seeds:
            out = speedup_experiment(paper_case(case, seed), seed, cap_s=args.cap,
                                     n_jobs=args.n_jobs,
                                     restart_after=args.restart_after or None)
            rows[case].append(out)
            mark = ">=" if out["speedup_is_lower_bound"] else "  "
            print(f"{case:>4} {seed:>4} {out['clustered_cost']:>10.1f} "
                  f"{out['clustered_time_s']:>8.3f} {out['ga_cost']:>9.1f} "
                  f"{out['ga_time_s']:>7.2f} "
                  f"{'yes' if out['target_reached'] else 'no':>7} {mark}{out['speedup']:>7.1f} "
                  f"{out['cost_ratio']:>13.3f}", flush=True)
    print("\nper case:")
    total = reached = 0
    for case, rs in rows.items():
        n_r = sum(r["target_reached"] for r in rs)
        total += len(rs)
        reached += n_r
        sp = [r["speedup"] for r in rs]
        print(f"  case {case}: reached {n_r}/{len(rs)}, speedup median "
              f"{'>=' if any(r['speedup_is_lower_bound'] for r in rs) else ''}"
              f"{statistics.median(sp):.1f} (min {min(sp):.1f}, max {max(sp):.1f}), "
              f"ga/clustered cost {statistics.mean(r['cost_ratio'] for r in rs):.3f}")
    print(f"target reached within the cap in {reached}/{total} runs")


if __name__ == "__main__":
    main()
