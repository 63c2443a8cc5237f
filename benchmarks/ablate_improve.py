"""Ablation of the clustered-ls improvement: which moves and settings earn their keep.

Starts every variant from the same route set (the clustered GA's when ``mrta_opt.pipeline``
exists, else ``nearest``) on Table 1 cases 2-5, and prints each variant's mean cost relative
to the full default configuration and its mean time. Run: ``python benchmarks/ablate_improve.py``.
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace

import numpy as np

from mrta_opt import paper_case
from mrta_opt.localsearch import MOVES, LSParams, improve_routes
from mrta_opt.methods import solve


def variants(base: LSParams) -> dict[str, LSParams]:
    out = {"default": base, "descent only": replace(base, ils_iterations=0)}
    for m in MOVES:
        out[f"no {m}"] = replace(base, moves=tuple(x for x in base.moves if x != m))
    for it in (250, 500, 2000):
        out[f"ils {it}"] = replace(base, ils_iterations=it)
    for k in (6, 20):
        out[f"neighbours {k}"] = replace(base, n_neighbours=k)
    out["max_segment 1"] = replace(base, max_segment=1)
    out["max_segment 2"] = replace(base, max_segment=2)
    out["accept 0"] = replace(base, accept_threshold=0.0)
    out["accept 0.03"] = replace(base, accept_threshold=0.03)
    out["ruin 3-25"] = replace(base, ruin_max=25)
    return out


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--cases", default="2,3,4,5")
    ap.add_argument("--seeds", default="0,1,2")
    ap.add_argument("--start", default=None, help="clustered-ga or nearest (default: GA if there)")
    args = ap.parse_args(argv)
    import importlib.util

    start = args.start or ("clustered-ga" if importlib.util.find_spec("mrta_opt.pipeline")
                           else "nearest")
    cases = [int(c) for c in args.cases.split(",")]
    seeds = [int(s) for s in args.seeds.split(",")]
    vs = variants(LSParams())
    # compile once before timing anything
    warm = paper_case(1, 0)
    improve_routes(warm, solve(warm, "nearest").solution.routes, np.random.default_rng(0),
                   LSParams(ils_iterations=5))
    rel: dict[str, list[float]] = {k: [] for k in vs}
    secs: dict[str, list[float]] = {k: [] for k in vs}
    for case in cases:
        for seed in seeds:
            inst = paper_case(case, seed)
            routes = solve(inst, start, seed=seed).solution.routes
            costs = {}
            for name, p in vs.items():
                t = time.perf_counter()
                _, info = improve_routes(inst, routes, np.random.default_rng(seed), p)
                secs[name].append(time.perf_counter() - t)
                costs[name] = info["final_cost"]
            for name in vs:
                rel[name].append(costs[name] / costs["default"])
        print(f"case {case} done", flush=True)
    print(f"start: {start}; cases {cases}; seeds {seeds}")
    print(f"{'variant':<20} {'cost/default mean':>18} {'max':>8} {'time s mean':>12}")
    for name in vs:
        r = np.array(rel[name])
        print(f"{name:<20} {r.mean():>18.4f} {r.max():>8.4f} {np.mean(secs[name]):>12.4f}")


if __name__ == "__main__":
    main()
