"""Evaluation in the spirit of the paper's Tables 4 and 5 (docs/MMP.md section 4).

Three kinds of numbers, kept apart:

* **planning effort** (Table 4 analogue): wall-clock of the whole allocation (k-means, assignment
  and dispatch for the clustered variant) after one warm-up call, and the hardware-independent
  count of bid evaluations ``sum_t |C_t|`` with the number of sequential decision rounds;
* **mission quality** (Table 5 analogue), scored from the routes in the fire time model by
  :func:`~.mission.mission_metrics`: average profit per robot, value remaining, mission makespan;
  beside the MMP variants, the MRTA literature's auctions (``ssi``, ``psi``, ``cbba``,
  ``hungarian``; issue 27), which allocate on the same instance as a routing problem (its
  travel lengths under ``sum``, no cap, as the fire scenario has none) and whose routes are
  scored by the same function (:func:`auction_mission`);
* **imitation accuracy** on held-out expert demonstrations, teacher-forced: top-1 agreement,
  decision regret under the expert's noise-free utility, the cosine between ``w`` and ``theta*``
  (the scale of ``w`` is not identified), and in rollout the fraction of tasks given to the same
  robot as in the expert's own rollout.

The cases are the paper's Table 1 sizes (``mrta_opt.core.generate.PAPER_CASES``: 20x4, 50x8,
100x10, 200x15, 200x25), not the (100, 12) and (150, 20) first planned (docs/MMP.md section 4),
so the tables line up column for column with the paper's Tables 4 and 5.
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable, Sequence
from functools import partial
from typing import Any

import numpy as np
import pandas as pd
from numpy.typing import ArrayLike, NDArray

from mrta_opt.blocks.imitation.dispatch import Plan, plan, plan_partitioned
from mrta_opt.blocks.imitation.expert import THETA_STAR, Demonstration, demonstrate
from mrta_opt.blocks.imitation.features import check_weights, score
from mrta_opt.blocks.imitation.mission import MissionMetrics, mission_metrics
from mrta_opt.blocks.imitation.mmp import pack
from mrta_opt.blocks.imitation.scenario import fire_case
from mrta_opt.core.generate import PAPER_CASES
from mrta_opt.core.instance import Instance
from mrta_opt.core.result import Result
from mrta_opt.core.solution import Solution
from mrta_opt.experiments.allocation import AUCTIONS
from mrta_opt.methods.mmp import cluster_owner
from mrta_opt.methods.registry import solve

__all__ = [
    "NEAREST_WEIGHTS",
    "auction_mission",
    "cosine",
    "evaluate_cases",
    "owner_agreement",
    "table4",
    "table5",
    "teacher_forced",
    "time_call",
]

#: The "nearest task" baseline: distance only.
NEAREST_WEIGHTS: tuple[float, float, float] = (1.0, 0.0, 0.0)


def cosine(w: ArrayLike, theta: ArrayLike = THETA_STAR) -> float:
    """Cosine of the angle between two weight vectors (0 if either is zero)."""
    a, b = check_weights(w), check_weights(theta, "theta")
    na, nb = float(np.linalg.norm(a)), float(np.linalg.norm(b))
    return float(a @ b) / (na * nb) if na > 0 and nb > 0 else 0.0


def teacher_forced(w: ArrayLike, demos: Sequence[Demonstration],
                   theta: ArrayLike = THETA_STAR) -> dict[str, float]:
    """Per-decision accuracy of ``w`` at the expert's own states.

    Returns
    -------
    dict
        ``agreement``: mean of ``1[argmax_k w . phi_tk = k_t^E]``; ``regret``: mean of
        ``max_k theta . phi_tk - theta . phi_t,khat`` (0 for ``w`` along ``theta``);
        ``decisions``: how many.
    """
    wv, th = check_weights(w), check_weights(theta, "theta")
    data = pack(demos)
    rows = np.arange(len(data))
    k_hat = np.argmax(np.where(data.mask, score(data.phi, wv), -np.inf), axis=1)
    u = np.where(data.mask, score(data.phi, th), -np.inf)
    return {
        "agreement": float(np.mean(k_hat == data.expert)),
        "regret": float(np.mean(u.max(axis=1) - u[rows, k_hat])),
        "decisions": float(len(data)),
    }


def _owners(instance: Instance, solution: Solution) -> NDArray[np.int64]:
    own = np.full(instance.n_tasks, -1, dtype=np.int64)
    for r, route in enumerate(solution.routes):
        own[list(route)] = r
    return own


def owner_agreement(instance: Instance, a: Solution, b: Solution) -> float:
    """Fraction of tasks that the two solutions give to the same robot."""
    if instance.n_tasks == 0:
        return 1.0
    return float(np.mean(_owners(instance, a) == _owners(instance, b)))


def time_call(fn: Callable[[], Any], repeats: int = 3) -> tuple[float, Any]:
    """Median wall-clock seconds of ``fn()`` over ``repeats`` calls after one warm-up call.

    Returns
    -------
    seconds, value
        The median time and the last call's return value.
    """
    value = fn()  # warm-up: imports, caches, thread pools
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        value = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), value


def auction_mission(instance: Instance, method: str, seed: int,
                    repeats: int = 0) -> tuple[float, Result, MissionMetrics]:
    """An auction's routes on a fire instance (the routing problem behind it, as
    :func:`mrta_opt.solve` runs any method, checked) and their mission score by
    :func:`~.mission.mission_metrics`, the MMP methods' own scorer.

    Returns
    -------
    seconds, result, metrics
        The median wall time of ``repeats`` timed solves after a warm-up (:func:`time_call`;
        with ``repeats=0`` the one solve's own ``runtime_s``), the result, the mission.
    """
    def run() -> Result:
        return solve(instance, method, seed=seed)

    if repeats > 0:
        seconds, res = time_call(run, repeats)
    else:
        res = run()
        seconds = res.runtime_s
    if res.solution is None:
        raise RuntimeError(f"{method} gave no routes on {instance.name}")
    return seconds, res, mission_metrics(instance, res.solution)


def _clustered(instance: Instance, w: NDArray[np.float64], seed: int) -> Plan:
    owner, _ = cluster_owner(instance, seed)
    return plan_partitioned(instance, w, owner)


def evaluate_cases(
    w: ArrayLike,
    cases: Sequence[int] = tuple(PAPER_CASES),
    seeds: Sequence[int] = (0, 1, 2, 3, 4),
    *,
    repeats: int = 3,
    check: Callable[[Instance, Solution], None] | None = None,
    progress: Callable[[str], None] | None = None,
    auctions: Sequence[str] = AUCTIONS,
) -> pd.DataFrame:
    """One row per (case, seed, method): effort, mission quality and accuracy.

    Methods: ``mmp`` and ``clustered-mmp`` with ``w``, for reference the ``expert``
    (``theta*`` through the same dispatcher, noise-free) and ``nearest`` (distance only), and
    the ``auctions`` (:func:`auction_mission`: their own allocation of the routing instance,
    scored like the others; no bids, rounds or teacher-forced numbers).

    Parameters
    ----------
    w
        The learned weights.
    cases
        Table 1 case numbers; instances are :func:`~.scenario.fire_case` (100 m arena, no cap).
    seeds
        Instance seeds (also the k-means seed).
    repeats
        Timed calls per allocation (median reported), after one warm-up.
    check
        Called with every solution (the benchmark passes the independent feasibility check).
    progress
        Called with a short line per instance.
    auctions
        The MRTA allocation methods scored beside them (``()``: none).

    Returns
    -------
    pandas.DataFrame
        Columns ``case, n_tasks, n_robots, seed, method, plan_s, dispatch_s, bids, rounds,
        avg_profit_per_robot, value_remaining, fire_makespan_s, total_distance,
        owner_agreement, tf_agreement, tf_regret``.
    """
    wv = check_weights(w)
    theta = np.asarray(THETA_STAR)
    rows: list[dict[str, Any]] = []
    for case in cases:
        for seed in seeds:
            inst = fire_case(case, seed)
            demo = demonstrate(inst)  # the expert's rollout, noise-free
            tf = teacher_forced(wv, [demo])
            owner, _ = cluster_owner(inst, seed)
            allocations: dict[str, Callable[[], Plan]] = {
                "mmp": partial(plan, inst, wv),
                "clustered-mmp": partial(_clustered, inst, wv, seed),
                "expert": partial(plan, inst, theta),
                "nearest": partial(plan, inst, np.asarray(NEAREST_WEIGHTS)),
            }
            dispatch_only: dict[str, Callable[[], Plan]] = {
                "clustered-mmp": partial(plan_partitioned, inst, wv, owner),
            }
            for method, fn in allocations.items():
                seconds, p = time_call(fn, repeats)
                dispatch_s = (time_call(dispatch_only[method], repeats)[0]
                              if method in dispatch_only else seconds)
                sol = p.solution()
                if check is not None:
                    check(inst, sol)
                m = mission_metrics(inst, sol)
                rows.append({
                    "case": case, "n_tasks": inst.n_tasks, "n_robots": inst.n_robots,
                    "seed": seed, "method": method, "plan_s": seconds, "dispatch_s": dispatch_s,
                    "bids": p.bids,
                    "rounds": p.steps, "avg_profit_per_robot": m.average_profit_per_robot,
                    "value_remaining": m.value_remaining, "fire_makespan_s": m.makespan,
                    "total_distance": m.travel,
                    "owner_agreement": owner_agreement(inst, sol, demo.plan.solution()),
                    "tf_agreement": tf["agreement"] if method == "mmp" else np.nan,
                    "tf_regret": tf["regret"] if method == "mmp" else np.nan,
                })
            for method in auctions:
                seconds, res, m = auction_mission(inst, method, seed, repeats)
                assert res.solution is not None
                if check is not None:
                    check(inst, res.solution)
                rows.append({
                    "case": case, "n_tasks": inst.n_tasks, "n_robots": inst.n_robots,
                    "seed": seed, "method": method, "plan_s": seconds, "dispatch_s": np.nan,
                    "bids": np.nan, "rounds": np.nan,
                    "avg_profit_per_robot": m.average_profit_per_robot,
                    "value_remaining": m.value_remaining, "fire_makespan_s": m.makespan,
                    "total_distance": m.travel,
                    "owner_agreement": owner_agreement(inst, res.solution, demo.plan.solution()),
                    "tf_agreement": np.nan, "tf_regret": np.nan,
                })
            if progress is not None:
                progress(f"case {case} seed {seed} done")
    return pd.DataFrame(rows)


def _mean_sd(s: pd.Series) -> str:
    sd = s.std(ddof=1) if len(s) > 1 else 0.0
    return f"{s.mean():.4g} ± {sd:.2g}"


def table4(df: pd.DataFrame) -> pd.DataFrame:
    """Planning effort per case (columns) for the two MMP variants: time, bids, rounds, ratio."""
    out: dict[str, dict[str, Any]] = {}
    for case, g in df.groupby("case"):
        col = f"case {case} ({g.n_tasks.iloc[0]}x{g.n_robots.iloc[0]})"
        a, b = g[g.method == "mmp"], g[g.method == "clustered-mmp"]
        out[col] = {
            "T_plan mmp (ms)": _mean_sd(1e3 * a.plan_s),
            "T_plan clustered-mmp (ms)": _mean_sd(1e3 * b.plan_s),
            "time ratio mmp / clustered": f"{a.plan_s.mean() / b.plan_s.mean():.3g}",
            "T_dispatch clustered-mmp (ms)": _mean_sd(1e3 * b.dispatch_s),
            "dispatch ratio mmp / clustered": f"{a.plan_s.mean() / b.dispatch_s.mean():.3g}",
            "bids mmp": f"{a.bids.mean():.0f}",
            "bids clustered-mmp": f"{b.bids.mean():.1f}",
            "bid ratio mmp / clustered": f"{a.bids.mean() / b.bids.mean():.3g}",
            "rounds mmp": f"{a.rounds.mean():.0f}",
            "rounds clustered-mmp": f"{b.rounds.mean():.1f}",
            "mission makespan mmp (s)": _mean_sd(a.fire_makespan_s),
            "mission makespan clustered (s)": _mean_sd(b.fire_makespan_s),
        }
    return pd.DataFrame(out)


def table5(df: pd.DataFrame) -> pd.DataFrame:
    """Mission quality and accuracy per case (columns), every method (the auctions' rows too,
    when ``df`` has them)."""
    out: dict[str, dict[str, Any]] = {}
    scored = ["mmp", "clustered-mmp", "expert", "nearest",
              *[a for a in AUCTIONS if (df.method == a).any()]]
    for case, g in df.groupby("case"):
        col = f"case {case} ({g.n_tasks.iloc[0]}x{g.n_robots.iloc[0]})"
        rec: dict[str, Any] = {}
        for method in scored:
            m = g[g.method == method]
            rec[f"avg profit/robot {method}"] = _mean_sd(m.avg_profit_per_robot)
        for method in scored:
            m = g[g.method == method]
            rec[f"value remaining % {method}"] = _mean_sd(100 * m.value_remaining)
        for method in [x for x in scored if x != "expert"]:
            m = g[g.method == method]
            rec[f"owner agreement {method}"] = f"{m.owner_agreement.mean():.3f}"
        m = g[g.method == "mmp"]
        rec["teacher-forced agreement (w)"] = f"{m.tf_agreement.mean():.3f}"
        rec["decision regret (w)"] = f"{m.tf_regret.mean():.2e}"
        out[col] = rec
    return pd.DataFrame(out)
