"""The section "MRTA allocation methods" of ``python -m mrta_opt.compare``'s report (issue 27).

The auctions of the MRTA literature (``ssi``, ``psi``, ``cbba`` on the complete graph,
``hungarian``; docs/METHODS.md) beside ``clustered-ga``, ``clustered-ls``, OR-Tools and the
bound, in two parts:

* on the Table 1 cases, the harness's own rows (the auctions run as units of the run, like
  every other method), each gap against the instance's best proven bound, the same as the
  report's gap table;
* on real layouts (``RunConfig.allocation_layouts``), the rows of the allocation experiment
  (:func:`mrta_opt.experiments.allocation.run`, placement seed 0, the references under
  OR-Tools' time limit, the certified bound alone as in that experiment), cached in the run's
  ``.cache/`` so a rerun redoes nothing;
* on the fire scenario of the same cases and seeds, when the run has ``mmp`` or
  ``clustered-mmp``: each auction's mission score beside theirs (:func:`fire_rows`; the
  auctions allocate on the fire instance as a routing problem and their routes are scored by
  :func:`mrta_opt.experiments.fire.auction_mission`, that is by the MMP methods' own
  :func:`~mrta_opt.blocks.imitation.mission.mission_metrics`).

Both are put in the allocation experiment's columns and drawn by its table and figure code
(:func:`~mrta_opt.experiments.allocation.section_table`,
:func:`~mrta_opt.experiments.allocation.plot_gaps`): one engine, two callers.
"""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Callable
from dataclasses import asdict
from pathlib import Path
from typing import Any

import pandas as pd

from mrta_opt.core.io import atomic_write_text
from mrta_opt.experiments.allocation import AUCTIONS, AllocationConfig, section_table
from mrta_opt.experiments.allocation import run as run_allocation
from mrta_opt.experiments.config import RunConfig

__all__ = ["FIGURE", "FIRE_METHODS", "REFERENCES", "SECTION_METHODS", "case_rows", "fire_markdown",
           "fire_rows", "layout_rows", "markdown", "wanted"]

#: The toolkit's methods the section puts beside the auctions, when the run has them.
REFERENCES = ("clustered-ga", "clustered-ls", "ortools")
#: The section's methods, in its order.
SECTION_METHODS = (*AUCTIONS, *REFERENCES)
#: The section's figure: gap against size per method.
FIGURE = "fig_allocation_gap.png"
_FAILED = ("error", "hung", "crashed")
#: The imitation-learning methods whose mission scores the auctions' are set beside.
FIRE_METHODS = ("mmp", "clustered-mmp")


def wanted(cfg: RunConfig) -> bool:
    """Whether the run reports the section: an auction among its methods, on the Table 1 cases
    (on the user's files the gap table already has every method's row)."""
    return not cfg.instances and any(m in cfg.methods for m in AUCTIONS)


def case_rows(df: pd.DataFrame) -> pd.DataFrame:
    """The harness's rows of the section's methods on the Table 1 cases, in the allocation
    experiment's columns, with one ``bound`` row per instance (the best proven bound; its
    ``status`` the method that proved it, its time that method's)."""
    if df.empty or "case" not in df:
        return pd.DataFrame()
    scenario = df["scenario"] if "scenario" in df else pd.Series("uniform", index=df.index)
    d = df[(scenario.fillna("uniform") == "uniform") & ~df["status"].isin(_FAILED)]
    rows: list[dict[str, Any]] = []
    for (case, seed), part in d.groupby(["case", "seed"], sort=True):
        here = [part[part["method"] == m] for m in SECTION_METHODS]
        if not any(len(h) for h, m in zip(here, SECTION_METHODS, strict=True) if m in AUCTIONS):
            continue
        bound = float(part["best_bound"].iloc[0])
        common = {"place": f"case {case}", "n_tasks": int(part["n_tasks"].iloc[0]),
                  "n_robots": int(part["n_robots"].iloc[0]), "seed": seed,
                  "objective": part["objective"].iloc[0] if "objective" in part else "sum",
                  "bound": bound}
        for h in here:
            for _, r in h.iterrows():
                cbba = r["method"] == "cbba"
                rows.append({**common, "method": r["method"], "status": r["status"],
                             "cost": r["cost"], "time_s": r["runtime_s"],
                             "cbba_rounds": r.get("consensus_rounds") if cbba else None,
                             "cbba_messages": r.get("messages") if cbba else None,
                             "cbba_round_bound": r.get("round_bound") if cbba else None,
                             "converged": r.get("converged") if cbba else None,
                             "gap": r["opt_gap"]})
        if math.isfinite(bound):
            lb = pd.to_numeric(part["lower_bound"], errors="coerce")
            prover = part[lb == lb.max()].iloc[0]
            rows.append({**common, "method": "bound", "status": prover["method"],
                         "cost": bound, "time_s": prover["runtime_s"], "gap": 0.0})
    return pd.DataFrame(rows)


def _layout_config(cfg: RunConfig) -> AllocationConfig:
    return AllocationConfig(
        cases=(), seeds=(0,), objective=cfg.objective or "sum",
        layouts=cfg.allocation_layouts, graphs=("complete",),
        references=tuple(m for m in REFERENCES if m in cfg.methods),
        reference_time_limit=cfg.ortools_time_limit, milp_time_limit=0.0,
        bound_time_limit=cfg.allocation_bound_time_limit)


def layout_rows(cfg: RunConfig, cache: Path | None, code: str, progress: bool = True,
                say: Callable[[str], None] | None = None) -> pd.DataFrame:
    """The allocation experiment's rows on ``cfg.allocation_layouts`` (empty when there are
    none), read from ``cache`` when a run of the same settings and code stored them there.

    Raises
    ------
    KeyboardInterrupt
        On a stop request while they run (nothing is stored).
    """
    if not cfg.allocation_layouts:
        return pd.DataFrame()
    acfg = _layout_config(cfg)
    blob = json.dumps({**asdict(acfg), "code": code}, sort_keys=True, default=str)
    path = (cache / f"allocation-layouts-{hashlib.sha1(blob.encode()).hexdigest()[:12]}.csv"
            if cache is not None else None)
    if path is not None and path.exists():
        return pd.read_csv(path)
    if say is not None:
        say(f"MRTA allocation methods on the layouts {', '.join(acfg.layouts)}")
    df = run_allocation(acfg, progress=progress)
    if path is not None:
        atomic_write_text(path, df.to_csv(index=False))
    return df


def markdown(rows: pd.DataFrame, cfg: RunConfig) -> list[str]:
    """The section's lines: what it holds, the table, where the bounds come from, the
    figure."""
    places = [*dict.fromkeys(rows["place"])]
    layouts = [p for p in places if not str(p).startswith("case ")]
    refs = [m for m in REFERENCES if m in set(rows["method"])]
    text = ("The MRTA literature's allocation rules as published (docs/METHODS.md; `cbba` on the "
            "complete graph; no local search after any of them)"
            + (f" beside the toolkit's {', '.join(refs)}. " if refs else ". ")
            + "On the Table 1 cases these are the run's own rows, seeds "
            f"{', '.join(map(str, cfg.seeds))}: the gap is `opt_gap`, against the best proven "
            "bound of the instance, as in the gap table.")
    if layouts:
        text += (f" On the real layouts {', '.join(layouts)} (the cities of a national TSP set, "
                 "robots at 1 in 21 of them drawn by placement seed 0, the default cap, open "
                 "routes; `python -m mrta_opt.experiments.allocation`'s rows) the references "
                 f"ran {cfg.ortools_time_limit:g} s and the gap is against the certified "
                 f"bound alone ({cfg.allocation_bound_time_limit:g} s; no MILP at 700-1,000 "
                 "tasks).")
    text += (" Time: the method's own seconds (the auctions stop by themselves). CBBA: the "
             "consensus rounds to agreement and the messages sent. Means over the seeds.")
    src = rows[rows["method"] == "bound"].groupby("place", sort=False)["status"].agg(
        lambda s: ", ".join(sorted(set(map(str, s)))))
    sources = "; ".join(f"{p}: {s}" for p, s in src.items())
    return ["## MRTA allocation methods", "", text, "", *section_table(rows), "",
            f"Bound rows: the mean bound beside the name; proved by: {sources}. All rows: "
            "`allocation.csv`.", "", f"![{FIGURE}]({FIGURE})", ""]


def fire_rows(df: pd.DataFrame, cfg: RunConfig) -> pd.DataFrame:
    """Mission scores on the fire scenario of the run's cases and seeds: the harness's rows of
    ``mmp`` and ``clustered-mmp`` (their ``info``), and each auction's, solved here on the same
    fire instance and scored by :func:`~mrta_opt.experiments.fire.auction_mission` (empty when
    the run has no fire row)."""
    from mrta_opt.experiments.fire import auction_mission
    from mrta_opt.experiments.places import case_instance

    if df.empty or "scenario" not in df or "case" not in df:
        return pd.DataFrame()
    fire = df[(df["scenario"] == "fire") & df["method"].isin(FIRE_METHODS)
              & ~df["status"].isin(_FAILED)]
    rows: list[dict[str, Any]] = []
    if not fire.empty:  # load each auction's compiled kernels once, untimed (as the workers do)
        for m in AUCTIONS:
            auction_mission(case_instance(1, 10_000, fire=True), m, 0)
    for _, part in fire.groupby(["case", "seed"], sort=True):
        case, seed = int(part["case"].iloc[0]), int(part["seed"].iloc[0])
        inst = case_instance(case, seed, fire=True)
        common = {"case": case, "n_tasks": inst.n_tasks, "n_robots": inst.n_robots, "seed": seed}
        for _, r in part.iterrows():
            rows.append({**common, "method": r["method"], "time_s": r["runtime_s"],
                         "avg_profit_per_robot": r["average_profit_per_robot"],
                         "value_remaining": r["value_remaining"],
                         "mission_s": r["fire_makespan_s"]})
        for m in AUCTIONS:
            seconds, _, score = auction_mission(inst, m, seed)
            rows.append({**common, "method": m, "time_s": seconds,
                         "avg_profit_per_robot": score.average_profit_per_robot,
                         "value_remaining": score.value_remaining,
                         "mission_s": score.makespan})
    return pd.DataFrame(rows)


def fire_markdown(rows: pd.DataFrame) -> list[str]:
    """The fire part of the section: the mean mission score per case and method."""
    lines = ["### The fire scenario: mission scores", "",
             "The fire scenario of the same cases and seeds (docs/MMP.md: no cap, the fire time "
             "model). The auctions allocate on the fire instance as a routing problem (its "
             "travel lengths, `sum`), knowing nothing of sizes, healths or the fire; every "
             "method's routes are scored by the same function "
             "(`mrta_opt.blocks.imitation.mission.mission_metrics`): the average profit per "
             "robot (m^2 saved minus metres travelled; the paper's Table 5 measure), the value "
             "remaining and the mission time. Means over the seeds; time: the method's own "
             "seconds.", "",
             "| case | N_t x N_a | method | avg profit / robot | value remaining % | "
             "mission time s | time s |",
             "|---|---|---|---|---|---|---|"]
    order = [*FIRE_METHODS, *AUCTIONS]
    for case, part in rows.groupby("case", sort=True):
        size = f"{int(part['n_tasks'].iloc[0])} x {int(part['n_robots'].iloc[0])}"
        for m in order:
            r = part[part["method"] == m]
            if r.empty:
                continue
            lines.append(f"| {case} | {size} | {m} | {r['avg_profit_per_robot'].mean():.1f} | "
                         f"{100 * r['value_remaining'].mean():.2f} | "
                         f"{r['mission_s'].mean():.1f} | {r['time_s'].mean():.3f} |")
    return [*lines, "", "All rows: `allocation_fire.csv`.", ""]
