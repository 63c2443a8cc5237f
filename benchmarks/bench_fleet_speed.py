"""Speed without fleet fields (issue 25, item 5): clustered-ls before and after, in one run.

Two worker processes, one importing the code before (``--old``: a directory holding the
``mrta_opt`` package, or ``--base REV``, whose tree ``git archive`` writes to a temporary
directory) and one this checkout's, each warm (kernels compiled or loaded) before any timing.
They take turns: for each repeat and each Table 1 case, the old code solves, then the new, so
both see the same load on a shared machine. Each solve is clustered-ls under its default round
budget (no clock decides the routes), timed by the result's ``runtime_s``, its
``local_search`` stage and the process's CPU seconds (steadier than the wall clock on a loaded
machine). Prints the median of each, their ratio new / old (issue 25 asks for at most 1.05),
and whether both found the same cost (they should: the same routes).

With ``--fleet-rounds N`` it measures instead the anytime search's rounds per second on
``N`` tasks and ``N / 20`` robots (closed routes), plain and with loads (90% of the capacity
used), a skill half the robots lack and every third robot's own cap (issue 25 asks for the
fleet's rate within 2x of the plain one), each twice in turns, ``--seconds`` each.

Run: ``python benchmarks/bench_fleet_speed.py [--base main | --old DIR] [--cases 1,2,3,4,5]
[--seeds 0] [--repeats 3] [--method clustered-ls]`` or
``python benchmarks/bench_fleet_speed.py --fleet-rounds 1000 [--seconds 10]``.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parents[1]


def _worker() -> None:
    """Read ``[method, case, seed]`` lines, answer each with a JSON line of its times."""
    import time

    from mrta_opt import paper_case, solve

    solve(paper_case(1, 0), "clustered-ls", seed=0, ils_iterations=5)  # warm-up
    print(json.dumps({"ready": True}), flush=True)
    for line in sys.stdin:
        method, case, seed = json.loads(line)
        inst = paper_case(case, seed)
        cpu = time.process_time()
        res = solve(inst, method, seed=seed)
        cpu = time.process_time() - cpu
        print(json.dumps({"runtime": res.runtime_s, "cost": res.cost, "cpu": cpu,
                          "ls": res.stage_times.get("local_search", float("nan"))}), flush=True)


class _Worker:
    def __init__(self, code: Path) -> None:
        env = dict(os.environ, PYTHONPATH=str(code))
        self.proc = subprocess.Popen([sys.executable, __file__, "--worker"], cwd=code, env=env,
                                     stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
        self._read()

    def _read(self) -> dict[str, Any]:
        assert self.proc.stdout is not None
        line = self.proc.stdout.readline()
        if not line:
            raise RuntimeError(f"the worker stopped (exit {self.proc.wait()})")
        return dict(json.loads(line))

    def run(self, method: str, case: int, seed: int) -> dict[str, Any]:
        assert self.proc.stdin is not None
        self.proc.stdin.write(json.dumps([method, case, seed]) + "\n")
        self.proc.stdin.flush()
        return self._read()

    def close(self) -> None:
        assert self.proc.stdin is not None
        self.proc.stdin.close()
        self.proc.wait()


def _fleet_rounds(n_t: int, seconds: float) -> None:
    """Rounds per second of the anytime search, plain and with fleet fields."""
    import numpy as np

    from mrta_opt import solve, uniform

    n_a = max(2, n_t // 20)
    base = uniform(n_t, n_a, 0, max_tasks_per_robot=None, return_to_start=True)
    rng = np.random.default_rng(0)
    demand = rng.integers(1, 10, size=n_t)
    capacity = float(np.ceil(demand.sum() / (0.9 * n_a)))
    fleet = base.with_(
        task_fields={"demand": demand.tolist(),
                     "skills": [["a"] if t % 5 == 0 else [] for t in range(n_t)]},
        robot_fields={"capacity": [capacity] * n_a,
                      "skills": [["a"] if r % 2 else [] for r in range(n_a)],
                      "max_tasks": [2 * n_t // n_a if r % 3 == 0 else None
                                    for r in range(n_a)]})
    solve(base, "clustered-ls", seed=0, ils_iterations=5)  # warm-up
    solve(fleet, "clustered-ls", seed=0, ils_iterations=5)
    print(f"clustered-ls, {n_t} tasks, {n_a} robots, time_limit {seconds:g} s")
    print(f"{'model':>6} {'cost':>10} {'rounds':>7} {'search s':>8} {'rounds/s':>8} {'start':>9}")
    rate: dict[str, list[float]] = {"plain": [], "fleet": []}
    for name, inst in (("plain", base), ("fleet", fleet)) * 2:
        res = solve(inst, "clustered-ls", seed=0, time_limit=seconds)
        ls = res.stage_times["local_search"]
        rate[name].append(res.info["iterations"] / ls)
        print(f"{name:>6} {res.cost:>10.1f} {res.info['iterations']:>7} {ls:>8.2f} "
              f"{rate[name][-1]:>8.0f} {res.info['start_repair']!s:>9}")
    ratio = statistics.mean(rate["fleet"]) / statistics.mean(rate["plain"])
    print(f"fleet / plain rounds per second: {ratio:.2f}")


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--old", type=Path, help="a directory holding the code before")
    ap.add_argument("--base", default="main", help="the revision before, when --old is not given")
    ap.add_argument("--cases", default="1,2,3,4,5")
    ap.add_argument("--seeds", default="0")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--method", default="clustered-ls")
    ap.add_argument("--fleet-rounds", type=int, default=0, metavar="N",
                    help="measure rounds per second on N tasks, plain and with a fleet")
    ap.add_argument("--seconds", type=float, default=10.0)
    args = ap.parse_args(argv)
    if args.worker:
        _worker()
        return
    if args.fleet_rounds:
        _fleet_rounds(args.fleet_rounds, args.seconds)
        return
    cases = [int(c) for c in args.cases.split(",")]
    seeds = [int(s) for s in args.seeds.split(",")]
    with tempfile.TemporaryDirectory() as tmp:
        old_dir = args.old
        if old_dir is None:
            old_dir = Path(tmp)
            tree = subprocess.run(["git", "archive", args.base, "mrta_opt"], cwd=HERE,
                                  check=True, capture_output=True).stdout
            subprocess.run(["tar", "-x", "-C", str(old_dir)], input=tree, check=True)
        print(f"old: {args.old or args.base}, new: {HERE}; warming up (compiling kernels)...",
              flush=True)
        old, new = _Worker(old_dir), _Worker(HERE)
        times: dict[tuple[int, int], dict[str, list[dict[str, Any]]]] = {
            (c, s): {"old": [], "new": []} for c in cases for s in seeds}
        try:
            for _ in range(args.repeats):
                for c in cases:
                    for s in seeds:
                        times[(c, s)]["old"].append(old.run(args.method, c, s))
                        times[(c, s)]["new"].append(new.run(args.method, c, s))
        finally:
            old.close()
            new.close()
    print(f"{args.method}, median of {args.repeats} (seconds; ratio new / old)")
    print(f"{'case':>4} {'seed':>4} {'old s':>8} {'new s':>8} {'ratio':>6} {'old ls':>8} "
          f"{'new ls':>8} {'ratio':>6} {'old cpu':>8} {'new cpu':>8} {'ratio':>6} "
          f"{'same cost':>9}")
    ratios, cpu_ratios = [], []
    for (c, s), runs in times.items():
        o = statistics.median(r["runtime"] for r in runs["old"])
        n = statistics.median(r["runtime"] for r in runs["new"])
        ol = statistics.median(r["ls"] for r in runs["old"])
        nl = statistics.median(r["ls"] for r in runs["new"])
        oc = statistics.median(r["cpu"] for r in runs["old"])
        nc = statistics.median(r["cpu"] for r in runs["new"])
        same = all(a["cost"] == b["cost"] for a, b in zip(runs["old"], runs["new"], strict=True))
        ratios.append(n / o)
        cpu_ratios.append(nc / oc)
        print(f"{c:>4} {s:>4} {o:>8.3f} {n:>8.3f} {n / o:>6.3f} {ol:>8.3f} {nl:>8.3f} "
              f"{nl / ol:>6.3f} {oc:>8.3f} {nc:>8.3f} {nc / oc:>6.3f} "
              f"{'yes' if same else 'NO':>9}")
    gm = statistics.geometric_mean(ratios)
    print(f"geometric mean of the total-time ratios: {gm:.3f} (max {max(ratios):.3f}); "
          f"of the CPU-time ratios: {statistics.geometric_mean(cpu_ratios):.3f} "
          f"(max {max(cpu_ratios):.3f})")


if __name__ == "__main__":
    main()
