"""The harness's tidy table: one row per unit, with the columns derived across the rows of one
instance (its best proven bound and best known cost, each row's certified gap to the one and
gap to the other, the paper's speedup over the non-clustering GA) and the library versions.
"""

from __future__ import annotations

import sys
from typing import Any

import pandas as pd

from mrta_opt.experiments.config import UnitKey

__all__ = ["tidy_table"]


def tidy_table(entries: dict[UnitKey, dict[str, Any]],
           versions: dict[str, str]) -> pd.DataFrame:
    """The tidy table, with the gap columns derived across methods of the same instance."""
    df = pd.DataFrame([e["row"] for e in entries.values()])
    if df.empty:
        return df
    # a Table 1 instance is made from its case and seed; a file's instance is the same for
    # every seed (the seeds only seed the methods), so its best bound is over all of them
    files = "instance" in df
    same = ["instance"] if files else ["case", "seed"]
    pair = ["instance", "seed"] if files else ["case", "seed"]
    for col in ("cost", "lower_bound", "runtime_s"):
        if col not in df:
            df[col] = float("nan")
    df["cost"] = pd.to_numeric(df["cost"], errors="coerce")
    df["lower_bound"] = pd.to_numeric(df["lower_bound"], errors="coerce")
    # a Series either way: with only failure rows there is no "scenario" column, and a bare
    # True would index a column named True
    routing = (df["scenario"].fillna("uniform") != "fire" if "scenario" in df
               else pd.Series(True, index=df.index))
    grp = df[routing].groupby(same)
    best_bound = grp["lower_bound"].max().rename("best_bound")
    best_known = grp["cost"].min().rename("best_known")
    df = df.join(best_bound, on=same).join(best_known, on=same)
    df.loc[~routing, ["best_bound", "best_known"]] = float("nan")
    df["opt_gap"] = (df["cost"] - df["best_bound"]) / df["best_bound"]
    # every cost passed the independent check, so a cost below a proven bound means the bound
    # is wrong: flag it loudly rather than print a negative gap
    df["below_best_bound"] = df["cost"] < df["best_bound"] * (1 - 1e-6)
    if df["below_best_bound"].any():
        bad = df[df["below_best_bound"]][[*pair, "method", "cost", "best_bound"]]
        print(f"WARNING: costs below a proven lower bound (a wrong bound):\n{bad}",
              file=sys.stderr)
    df["gap_to_best_known"] = (df["cost"] - df["best_known"]) / df["best_known"]
    if "published" in df:
        # a file's published solution (places.published_cost), priced by the check
        published = pd.to_numeric(df["published"], errors="coerce")
        df["gap_to_published"] = (df["cost"] - published) / published
    # the paper's speedup: non-clustering GA time to reach the clustered GA's cost / clustered
    ga_time = df[df["method"] == "ga"].set_index(pair)["runtime_s"]
    df["speedup_vs_ga"] = float("nan")
    if not ga_time.empty:
        idx = pd.MultiIndex.from_frame(df[pair])
        ga_t = pd.Series(ga_time.reindex(idx).to_numpy(), index=df.index)
        df["speedup_vs_ga"] = ga_t / pd.to_numeric(df["runtime_s"], errors="coerce")
        df.loc[~routing, "speedup_vs_ga"] = float("nan")
    for pkg, ver in versions.items():
        df[f"version_{pkg}"] = ver
    front = ["case", "instance", "seed", "method", "model", "status", "n_tasks", "n_robots",
             "objective", "cost", "makespan", "length", "lower_bound", "best_bound", "opt_gap",
             "best_known", "gap_to_best_known", "published", "gap_to_published", "runtime_s",
             "speedup_vs_ga", "checked"]
    cols = [c for c in front if c in df] + [c for c in df if c not in front]
    return df[cols].sort_values(pair, kind="stable").reset_index(drop=True)
