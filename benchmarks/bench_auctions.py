"""The MRTA allocation methods (ssi, psi, cbba, hungarian) at issue 27's scale: wall time of
each at 1,000 tasks and 50 robots (target: under 5 s each on the 2-core machine), CBBA on a
complete graph and on a ring, under each objective, with and without the default cap.

Every method runs once on a small instance first, so that the compiled kernels are loaded
(``cache=True``: a fresh checkout compiles them on that first run, once) and the times are the
allocation's, as a team running it again would see. ``min s`` / ``max s`` are the wall time
of :func:`mrta_opt.solve` (the allocation and the independent check) over the repeats, ``cpu
s`` the least CPU time of this process over them (on a shared machine the wall time carries
the other jobs' load, the CPU time much less; the load average is printed at the start and the
end); ``cost`` the checked cost
under the instance's objective. For CBBA the consensus rounds, the paper's bound
``min(N_t, L_t N_a) D`` and the messages are printed too.

The last table is a measured fact, not a claim: on small instances, how often CBBA's routes
equal SSI's (the paper's Theorem 1 says CBBA ends with the sequential greedy solution for
diminishing scores; stale bids of released tasks steer it elsewhere on some instances, see
docs/METHODS.md).

Run: ``python benchmarks/bench_auctions.py [--tasks 1000] [--robots 50] [--seed 0]
[--repeat 3] [--agree 200]``.
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import numpy as np

from mrta_opt import solve, uniform

METHODS = ("ssi", "psi", "cbba", "hungarian")


def _row(label: str, inst: object, method: str, repeat: int, **options: object) -> float:
    times = []
    cpu = []
    res = None
    for _ in range(repeat):
        t, c = time.perf_counter(), time.process_time()
        res = solve(inst, method, **options)  # type: ignore[arg-type]
        times.append(time.perf_counter() - t)
        cpu.append(time.process_time() - c)
    assert res is not None and res.checked
    extra = ""
    if method == "cbba":
        i = res.info
        extra = (f"rounds {i['consensus_rounds']:>3} (bound {i['round_bound']}), "
                 f"messages {i['messages']:,}, converged {i['converged']}")
    best = min(times)
    print(f"| {label:<34} | {method + ' ' + str(options.get('graph', '')):<16} "
          f"| {best:7.2f} | {max(times):7.2f} | {min(cpu):7.2f} | {res.cost:10.1f} | {extra} |")
    return best


def _load() -> str:
    """The 1, 5 and 15 minute load averages (``uptime``'s)."""
    return ", ".join(f"{x:.2f}" for x in os.getloadavg())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--tasks", type=int, default=1000)
    ap.add_argument("--robots", type=int, default=50)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--repeat", type=int, default=3, help="runs per row (min and max shown)")
    ap.add_argument("--agree", type=int, default=200,
                    help="small instances on which CBBA's routes are compared with SSI's")
    a = ap.parse_args()
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, python "
          f"{platform.python_version()}; {a.tasks} tasks, {a.robots} robots, seed {a.seed}; "
          f"load average {_load()}\n")
    warm = uniform(30, 4, 0)
    for m in METHODS:
        solve(warm, m)
    print("| instance                           | method           | min s   | max s   "
          "| cpu s   | cost       | CBBA |")
    print("|---|---|---|---|---|---|---|")
    worst = 0.0
    for objective in ("sum", "makespan", "sum+makespan"):
        for cap in ("default", None):
            inst = uniform(a.tasks, a.robots, a.seed, objective=objective,
                           max_tasks_per_robot=cap)
            label = f"{objective}, cap {inst.cap}"
            for m in METHODS:
                worst = max(worst, _row(label, inst, m, a.repeat))
            worst = max(worst, _row(label, inst, "cbba", a.repeat, graph="ring"))
    print(f"\nslowest row (min over repeats): {worst:.2f} s; target 5 s; load average "
          f"{_load()}")

    if a.agree:
        print("\nCBBA's routes against SSI's (same seed, complete graph), uniform instances "
              "of 8-20 tasks, 2-5 robots, seeds 0..:")
        print("| objective | instances | same routes | same cost (1e-9) | CBBA cheaper "
              "| SSI cheaper |")
        print("|---|---|---|---|---|---|")
        rng = np.random.default_rng(a.seed)
        for objective in ("sum", "makespan", "sum+makespan"):
            same = same_cost = cbba_better = ssi_better = 0
            for s in range(a.agree):
                n_t, n_a = int(rng.integers(8, 21)), int(rng.integers(2, 6))
                closed = bool(s % 2)
                inst = uniform(n_t, n_a, s, objective=objective, return_to_start=closed)
                r_s, r_c = solve(inst, "ssi", seed=s), solve(inst, "cbba", seed=s)
                assert r_s.solution is not None and r_c.solution is not None
                same += r_s.solution.routes == r_c.solution.routes
                assert r_s.cost is not None and r_c.cost is not None
                if abs(r_s.cost - r_c.cost) <= 1e-9 * max(1.0, r_s.cost):
                    same_cost += 1
                elif r_c.cost < r_s.cost:
                    cbba_better += 1
                else:
                    ssi_better += 1
            print(f"| {objective} | {a.agree} | {same} | {same_cost} | {cbba_better} "
                  f"| {ssi_better} |")


if __name__ == "__main__":
    main()
