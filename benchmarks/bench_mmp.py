"""Tables 4 and 5 analogues for MMP and clustered MMP on the fire scenario (paper section 7),
with the MRTA auctions' mission scores beside them (Table 5 analogue).

Usage: ``python benchmarks/bench_mmp.py [--seeds 0,1,2,3,4] [--cases 1,2,3,4,5] [--repeats 3]``

Prints measured numbers only. Weights are trained once (10 noise-free demonstrations, 20
buildings, 4 robots; the train-mmp defaults) and reused for every case and both variants; every
allocation is also passed through the toolkit's independent check (``mrta_opt.solve`` with
the same weights) so a row is only reported for feasible routes. Wall-clock numbers come from a
machine shared with other jobs: read them as rough, and the bid counts as the real comparison.
"""

from __future__ import annotations

import argparse
import platform
import time

import numpy as np
import pandas as pd

from mrta_opt.blocks.imitation.expert import THETA_STAR, Expert, make_demonstrations
from mrta_opt.blocks.imitation.train import TrainConfig, train
from mrta_opt.core.instance import Instance
from mrta_opt.core.solution import Solution, evaluate
from mrta_opt.experiments.fire import (
    NEAREST_WEIGHTS,
    cosine,
    evaluate_cases,
    table4,
    table5,
    teacher_forced,
)


def _ints(text: str) -> list[int]:
    return [int(x) for x in text.split(",") if x.strip()]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=_ints, default=[0, 1, 2, 3, 4])
    ap.add_argument("--cases", type=_ints, default=[1, 2, 3, 4, 5])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--held-out", type=int, default=50, help="held-out demonstrations (20x4)")
    a = ap.parse_args()
    pd.set_option("display.width", 250)
    pd.set_option("display.max_columns", 20)
    pd.set_option("display.max_colwidth", 30)
    print(f"python {platform.python_version()}, numpy {np.__version__}, {platform.machine()}; "
          "shared 2-core machine, timings are noisy")

    # --- training and held-out accuracy (20 buildings, 4 robots) ---------------------------
    rows = []
    w_main = None
    for tau in (0.0, 0.1):
        t0 = time.perf_counter()
        est, _ = train(TrainConfig(tau=tau))
        t_train = time.perf_counter() - t0
        held = make_demonstrations(a.held_out, 20, 4, seed=(0, 1), expert=Expert(tau=tau))
        for name, w in (("learned", est.weights_), ("oracle theta*", np.asarray(THETA_STAR)),
                        ("nearest", np.asarray(NEAREST_WEIGHTS)),
                        ("random", np.random.default_rng(7).normal(size=3))):
            tf = teacher_forced(w, held)
            rows.append({"expert tau": tau, "weights": name,
                         "w": np.round(w / np.linalg.norm(w), 4).tolist(),
                         "cos to theta*": round(cosine(w), 5),
                         "held-out agreement": round(tf["agreement"], 4),
                         "decision regret": f"{tf['regret']:.2e}",
                         "epochs": est.n_iter_ if name == "learned" else "",
                         "T_train (s)": round(t_train, 3) if name == "learned" else ""})
        if tau == 0.0:
            w_main = est.weights_
    print(f"\nAccuracy on {a.held_out} held-out demonstrations (20 buildings, 4 robots; "
          f"{int(teacher_forced(THETA_STAR, held)['decisions'])} decisions), trained on 10 demos:")
    print(pd.DataFrame(rows).to_string(index=False))
    assert w_main is not None

    # --- Table 4 and 5 analogues ------------------------------------------------------------
    def check(inst: Instance, sol: Solution) -> None:
        ev = evaluate(inst, sol)
        if not ev.feasible:
            raise SystemExit(f"infeasible allocation on {inst.name}: {ev.reason}")

    # every reported variant also goes once through the registry's solve() and its check
    from mrta_opt.blocks.imitation.scenario import fire_case
    from mrta_opt.methods.registry import solve

    for case in a.cases:
        inst = fire_case(case, a.seeds[0])
        for method in ("mmp", "clustered-mmp"):
            r = solve(inst, method, seed=a.seeds[0], weights=w_main.tolist())
            assert r.checked

    t0 = time.perf_counter()
    df = evaluate_cases(w_main, a.cases, a.seeds, repeats=a.repeats, check=check)
    print(f"\n{len(a.cases)} cases x {len(a.seeds)} seeds x {df.method.nunique()} methods in "
          f"{time.perf_counter() - t0:.1f} s; fire instances: 100 m arena, no cap, speed 1 m/s, "
          "service 5 s, decay 0.2 %/s")
    print("\nTable 4 analogue: planning effort (mean ± sd over seeds; median of "
          f"{a.repeats} timed calls after a warm-up)")
    print(table4(df).to_string())
    print("\nTable 5 analogue: mission quality (fire time model) and accuracy")
    print(table5(df).to_string())
    g = df.groupby(["case", "method"]).bids.mean().unstack()
    ratio = (g["mmp"] / g["clustered-mmp"]).round(2)
    print("\nBid evaluations non-clustered / clustered per case: "
          + ", ".join(f"case {c}: {v}" for c, v in ratio.items()))


if __name__ == "__main__":
    main()
