"""``python -m mrta_opt.compare``: how good is the clustering method, really?

Runs the paper's Table 1 cases with every method, one after the other in one worker process,
and writes tidy tables (CSV, Markdown, LaTeX) and figures to ``results/``. Each finished
(case, seed, method) is cached under ``results/.cache/``: an interrupted run loses nothing, and
a rerun skips what is done. A method that crashes or hangs becomes a failure row.

The MILP runs last for each instance, warm-started from the best heuristic solution, so every
row of an instance on which the MILP found a bound gets a certified optimality gap
``(cost - best proven bound) / best proven bound``.
"""

from __future__ import annotations

import argparse
import contextlib
import hashlib
import json
import multiprocessing
import platform
import sys
import time
import traceback
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures import TimeoutError as FutureTimeout
from concurrent.futures.process import BrokenProcessPool
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

from mrta_opt.core import interrupt
from mrta_opt.core.errors import InputError
from mrta_opt.core.generate import PAPER_CASES, paper_case
from mrta_opt.core.io import read_json, write_json
from mrta_opt.core.solution import Solution, evaluate
from mrta_opt.core.status import Status
from mrta_opt.experiments.config import DEFAULT_METHODS, FIRE_METHODS, MODEL_OF, RunConfig
from mrta_opt.methods.registry import available_methods, solve

__all__ = ["DEFAULT_METHODS", "RunConfig", "RunInterrupted", "main", "run"]

def _versions() -> dict[str, str]:
    from importlib.metadata import PackageNotFoundError, version

    out = {}
    for pkg in ("numpy", "scipy", "pandas", "scikit-learn", "ortools", "cvxpy", "highspy",
                "numba"):
        try:
            out[pkg] = version(pkg)
        except PackageNotFoundError:
            out[pkg] = "absent"
    return out


def machine() -> str:
    """A one-line description of this machine, for the reports."""
    import os

    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return (f"{cpu}, {os.cpu_count()} cores, Python {platform.python_version()}, "
            f"{platform.system()} {platform.release()}")


def _instance_for(case: int, seed: int, fire: bool) -> Any:
    if fire:
        from mrta_opt.blocks.imitation.scenario import fire_case

        return fire_case(case, seed)
    return paper_case(case, seed)


_WARMED: set[str] = set()


def _warm_up(method: str, fire: bool) -> None:
    """Run ``method`` once, untimed, on a small instance in this worker process.

    The first call of a method pays for imports, numba's compiled-code loading and k-means'
    thread start-up; without this the first timed row of each method (case 1, seed 0) would
    carry that one-off cost and distort the speedups.
    """
    if method in _WARMED:
        return
    _WARMED.add(method)
    small = _instance_for(1, 10_000, fire)
    # the timed run that follows reports any real failure
    with contextlib.suppress(Exception):
        solve(small, method, seed=0,
              time_limit=0.5 if method in ("ortools", "ga", "milp") else None)


def run_unit(case: int, seed: int, method: str, time_limit: float | None, n_jobs: int,
             extra: dict[str, Any]) -> dict[str, Any]:
    """Solve one (case, seed, method) and return a JSON-ready cache entry (row + routes)."""
    fire = method in FIRE_METHODS
    _warm_up(method, fire)
    inst = _instance_for(case, seed, fire)
    warm = extra.pop("warm_start", None)
    warm_sol = Solution(warm) if warm is not None else None
    t0 = time.perf_counter()
    res = solve(inst, method, seed=seed, time_limit=time_limit, n_jobs=n_jobs,
                warm_start=warm_sol, **extra)
    wall = time.perf_counter() - t0
    row = res.to_record()
    row.update(case=case, n_tasks=inst.n_tasks, n_robots=inst.n_robots,
               model=MODEL_OF.get(method, "routing"),
               cap=inst.max_tasks_per_robot, scenario="fire" if fire else "uniform",
               time_limit_s=time_limit, wall_s=wall, error="")
    # a unit cut short by a stop request is no measurement: the parent does not cache it
    row["interrupted"] = bool(res.info.get("interrupted", False))
    return {"row": row,
            "routes": res.solution.to_lists() if res.solution is not None else None,
            "history": [list(h) for h in res.history]}


# ---------------------------------------------------------------- the orchestrator (parent)

@dataclass
class _Worker:
    """One worker process, replaced when a unit crashes it or hangs."""

    pool: ProcessPoolExecutor | None = None
    restarts: int = 0

    def submit(self, fn: Callable[..., Any], *args: Any) -> Any:
        if self.pool is None:
            # fork where the platform has it: the worker then sees methods registered at run
            # time (a user's own heuristic), and starts without re-importing everything
            ctx = (multiprocessing.get_context("fork")
                   if "fork" in multiprocessing.get_all_start_methods() else None)
            self.pool = ProcessPoolExecutor(max_workers=1, mp_context=ctx)
        return self.pool.submit(fn, *args)

    def kill(self) -> None:
        if self.pool is not None:
            for p in list(getattr(self.pool, "_processes", {}).values()):
                p.kill()
            self.pool.shutdown(wait=False, cancel_futures=True)
            self.pool = None
            self.restarts += 1

    def close(self) -> None:
        if self.pool is not None:
            self.pool.shutdown(wait=True)
            self.pool = None


def _fingerprint(versions: dict[str, str]) -> str:
    """A hash of mrta_opt's own source files and the library versions."""
    h = hashlib.sha1(json.dumps(versions, sort_keys=True).encode())
    root = Path(__file__).resolve().parent
    for path in sorted(root.rglob("*.py")):
        h.update(path.relative_to(root).as_posix().encode())
        h.update(path.read_bytes())
    return h.hexdigest()[:12]


def _key(case: int, seed: int, method: str, params: dict[str, Any]) -> str:
    blob = json.dumps({"case": case, "seed": seed, "method": method, **params}, sort_keys=True)
    return f"case{case}-seed{seed}-{method}-{hashlib.sha1(blob.encode()).hexdigest()[:10]}"


#: Statuses a cached row may have: the four of mrta_opt.core.status and the harness's own failures
#: (error rows are never cached).
_CACHED_STATUSES = {s.value for s in Status} | {"hung", "crashed"}


def _entry_holds(entry: Any, case: int, seed: int, method: str) -> bool:
    """Whether a cache entry is whole and true: its row names this unit, and its routes, when
    it has any, are feasible on the instance at the cost the row states."""
    if not isinstance(entry, dict):
        return False
    row, routes, history = entry.get("row"), entry.get("routes"), entry.get("history")
    if not isinstance(row, dict) or not isinstance(history, list):
        return False
    if (row.get("case"), row.get("seed"), row.get("method")) != (case, seed, method):
        return False
    if row.get("status") not in _CACHED_STATUSES or row.get("interrupted"):
        return False
    if routes is None:
        return row.get("cost") is None
    cost = row.get("cost")
    if row.get("checked") is not True or isinstance(cost, bool) or not isinstance(
            cost, int | float):
        return False
    try:
        ev = evaluate(_instance_for(case, seed, method in FIRE_METHODS), Solution(routes))
    except InputError:
        return False
    return ev.feasible and abs(ev.cost - cost) <= 1e-6 * abs(ev.cost) + 1e-9


@dataclass
class _Cache:
    folder: Path
    hits: int = 0
    entries: dict[str, dict[str, Any]] = field(default_factory=dict)

    def get(self, key: str, unit: tuple[int, int, str]) -> dict[str, Any] | None:
        """The cached entry of ``unit``, or ``None`` when it is missing, damaged or false."""
        p = self.folder / f"{key}.json"
        if not p.exists():
            return None
        try:
            entry = read_json(p)
        except InputError:
            return None  # truncated or not JSON: simply redone
        if not _entry_holds(entry, *unit):
            return None  # hand-edited, or from other code: redone, not trusted
        self.hits += 1
        result: dict[str, Any] = entry
        return result

    def put(self, key: str, entry: dict[str, Any]) -> None:
        write_json(self.folder / f"{key}.json", entry)


def _failure(case: int, seed: int, method: str, time_limit: float | None, error: str,
             status: str = "error") -> dict[str, Any]:
    n_t, n_a = PAPER_CASES[case]
    return {"row": {"case": case, "seed": seed, "method": method, "status": status,
                    "n_tasks": n_t, "n_robots": n_a, "time_limit_s": time_limit,
                    "checked": False, "error": error[:800]},
            "routes": None, "history": []}


class RunInterrupted(Exception):
    """A stop request (Ctrl-C, SIGTERM) ended :func:`run` between or during units.

    Attributes
    ----------
    kept, total
        Units whose rows are in the cache (a rerun skips them), and units in the run.
    """

    def __init__(self, kept: int, total: int) -> None:
        self.kept, self.total = kept, total
        super().__init__(f"interrupted; {kept} of {total} rows kept; rerun to resume")


def run(config: RunConfig | None = None, out: str | Path | None = "results",
        progress: bool = True, log: Callable[[str], None] | None = None) -> pd.DataFrame:
    """Run the harness and return one row per (case, seed, method).

    Parameters
    ----------
    config
        What to run; :class:`RunConfig` defaults when ``None``.
    out
        Folder for the cache, tables and figures; ``None`` keeps everything in memory (no
        cache, no files).
    progress
        Show a progress bar with an ETA on stderr.
    log
        Where one-line notes go (default: stderr).

    Raises
    ------
    RunInterrupted
        On a stop request (:mod:`mrta_opt.core.interrupt`; the command line turns Ctrl-C and
        SIGTERM into one): the unit running is abandoned, finished units stay cached, and no
        table is written.
    """
    from tqdm.auto import tqdm

    cfg = config or RunConfig()
    say = log or (lambda s: print(s, file=sys.stderr))
    out_dir = Path(out) if out is not None else None
    if out_dir is not None:
        from mrta_opt.core.io import check_output_path

        # before the first unit, not when its row is cached: --out naming a file, or a folder
        # this process cannot write to, is bad input
        if out_dir.exists() and not out_dir.is_dir():
            raise InputError("out", f"{str(out_dir)!r} is a file; expected a folder")
        check_output_path(out_dir / ".cache" / "probe.json", field="out")
    cache = _Cache(out_dir / ".cache") if out_dir is not None else None
    routing = [m for m in cfg.methods if m not in FIRE_METHODS]
    fire = [m for m in cfg.methods if m in FIRE_METHODS]
    units = [(c, s, m) for c in cfg.cases for s in cfg.seeds for m in routing + fire]
    entries: dict[tuple[int, int, str], dict[str, Any]] = {}
    worker = _Worker()
    versions = _versions()
    code = _fingerprint(versions)
    bar = tqdm(total=len(units), disable=not progress, unit="run", file=sys.stderr,
               dynamic_ncols=True)
    kept = 0
    try:
        for case, seed, method in units:
            if interrupt.requested():
                raise RunInterrupted(kept, len(units))
            bar.set_description(f"case {case} seed {seed} {method:<13}")
            tl = cfg.time_limit_for(method)
            extra: dict[str, Any] = {}
            if method == "ga" and (case, seed, "clustered-ga") in entries:
                target = entries[(case, seed, "clustered-ga")]["row"].get("cost")
                if target is not None:
                    extra["target"] = target
                    extra["restart_after"] = cfg.ga_restart_after
            if method == "milp":
                best = _best_routes(entries, case, seed)
                if best is not None:
                    extra["warm_start"] = best
            # the code and library fingerprint: a rerun after a change redoes the rows
            params = {"time_limit": tl, "n_jobs": cfg.n_jobs, "code": code,
                      **{k: v for k, v in extra.items() if k != "warm_start"},
                      "warm_cost": _best_cost(entries, case, seed) if method == "milp" else None}
            key = _key(case, seed, method, params)
            entry = cache.get(key, (case, seed, method)) if cache is not None else None
            if entry is None:
                got = _run_guarded(worker, cfg, case, seed, method, tl, extra)
                if got is None or interrupt.requested():
                    raise RunInterrupted(kept, len(units))  # the unit's row is not kept
                entry = got
                if entry["row"].get("interrupted"):
                    # the worker alone was signalled: a cut-short row, recorded but not cached
                    worker.kill()
                    entry["row"]["status"], entry["row"]["error"] = "interrupted", (
                        "the worker was interrupted; rerun to redo")
                elif cache is not None and entry["row"].get("status") != "error":
                    cache.put(key, entry)
                    kept += 1
            elif cache is not None:
                kept += 1
            entries[(case, seed, method)] = entry
            bar.update(1)
    except KeyboardInterrupt:  # a second Ctrl-C, or one outside interrupt.handling()
        worker.kill()
        raise RunInterrupted(kept, len(units)) from None
    except RunInterrupted:
        worker.kill()  # a unit may still be running: do not wait for it
        raise
    finally:
        bar.close()
        worker.close()
    if cache is not None and cache.hits:
        say(f"resumed: {cache.hits} of {len(units)} runs were already done (cache in "
            f"{cache.folder})")
    df = _frame(entries, versions)
    if out_dir is not None:
        from mrta_opt.experiments.report import write_report

        write_report(df, entries, out_dir, cfg, machine=machine(),
                     command=" ".join(["python -m mrta_opt.compare", *sys.argv[1:]]))
    return df


#: Seconds between two looks at the stop flag while a unit runs in the worker.
_POLL_S = 0.1


def _run_guarded(worker: _Worker, cfg: RunConfig, case: int, seed: int, method: str,
                 tl: float | None, extra: dict[str, Any]) -> dict[str, Any] | None:
    """The unit's entry, a failure entry, or ``None`` when a stop was requested meanwhile."""
    budget = cfg.hang_factor * (tl or 10.0) + cfg.hang_grace_s
    try:
        fut = worker.submit(run_unit, case, seed, method, tl, cfg.n_jobs, dict(extra))
        t_end = time.monotonic() + budget
        while True:
            # in slices: the signal handler only sets a flag, and a unit may run for minutes
            try:
                result: dict[str, Any] = fut.result(timeout=max(0.0, min(
                    _POLL_S, t_end - time.monotonic())))
                return result
            except FutureTimeout:
                if interrupt.requested():
                    return None
                if time.monotonic() >= t_end:
                    raise
    except FutureTimeout:
        worker.kill()
        return _failure(case, seed, method, tl, f"killed after {budget:.0f} s (hung)", "hung")
    except BrokenProcessPool:
        worker.kill()
        return _failure(case, seed, method, tl, "the worker process died (crash)", "crashed")
    except Exception as e:  # a method's own exception, raised in the worker
        return _failure(case, seed, method, tl,
                        f"{type(e).__name__}: {e}\n{traceback.format_exc(limit=3)}")


def _feasible_entries(entries: dict[tuple[int, int, str], dict[str, Any]], case: int,
                      seed: int) -> list[dict[str, Any]]:
    return [e for (c, s, m), e in entries.items()
            if c == case and s == seed and m not in FIRE_METHODS and e["routes"] is not None
            and e["row"].get("checked")]


def _best_routes(entries: dict[tuple[int, int, str], dict[str, Any]], case: int,
                 seed: int) -> list[list[int]] | None:
    cands = _feasible_entries(entries, case, seed)
    if not cands:
        return None
    best: list[list[int]] = min(cands, key=lambda e: e["row"]["cost"])["routes"]
    return best


def _best_cost(entries: dict[tuple[int, int, str], dict[str, Any]], case: int,
               seed: int) -> float | None:
    cands = _feasible_entries(entries, case, seed)
    return round(min(e["row"]["cost"] for e in cands), 6) if cands else None


def _frame(entries: dict[tuple[int, int, str], dict[str, Any]],
           versions: dict[str, str]) -> pd.DataFrame:
    """The tidy table, with the gap columns derived across methods of the same instance."""
    df = pd.DataFrame([e["row"] for e in entries.values()])
    if df.empty:
        return df
    for col in ("cost", "lower_bound", "runtime_s"):
        if col not in df:
            df[col] = float("nan")
    df["cost"] = pd.to_numeric(df["cost"], errors="coerce")
    df["lower_bound"] = pd.to_numeric(df["lower_bound"], errors="coerce")
    # a Series either way: with only failure rows there is no "scenario" column, and a bare
    # True would index a column named True
    routing = (df["scenario"].fillna("uniform") != "fire" if "scenario" in df
               else pd.Series(True, index=df.index))
    grp = df[routing].groupby(["case", "seed"])
    best_bound = grp["lower_bound"].max().rename("best_bound")
    best_known = grp["cost"].min().rename("best_known")
    df = df.join(best_bound, on=["case", "seed"]).join(best_known, on=["case", "seed"])
    df.loc[~routing, ["best_bound", "best_known"]] = float("nan")
    df["opt_gap"] = (df["cost"] - df["best_bound"]) / df["best_bound"]
    # every cost passed the independent check, so a cost below a proven bound means the bound
    # is wrong: flag it loudly rather than print a negative gap
    df["below_best_bound"] = df["cost"] < df["best_bound"] * (1 - 1e-6)
    if df["below_best_bound"].any():
        bad = df[df["below_best_bound"]][["case", "seed", "method", "cost", "best_bound"]]
        print(f"WARNING: costs below a proven lower bound (a wrong bound):\n{bad}",
              file=sys.stderr)
    df["gap_to_best_known"] = (df["cost"] - df["best_known"]) / df["best_known"]
    # the paper's speedup: non-clustering GA time to reach the clustered GA's cost / clustered
    ga_time = df[df["method"] == "ga"].set_index(["case", "seed"])["runtime_s"]
    df["speedup_vs_ga"] = float("nan")
    if not ga_time.empty:
        idx = pd.MultiIndex.from_frame(df[["case", "seed"]])
        ga_t = pd.Series(ga_time.reindex(idx).to_numpy(), index=df.index)
        df["speedup_vs_ga"] = ga_t / pd.to_numeric(df["runtime_s"], errors="coerce")
        df.loc[~routing, "speedup_vs_ga"] = float("nan")
    for pkg, ver in versions.items():
        df[f"version_{pkg}"] = ver
    front = ["case", "seed", "method", "model", "status", "n_tasks", "n_robots", "cost", "makespan",
             "lower_bound", "best_bound", "opt_gap", "best_known", "gap_to_best_known",
             "runtime_s", "speedup_vs_ga", "checked"]
    cols = [c for c in front if c in df] + [c for c in df if c not in front]
    return df[cols].sort_values(["case", "seed"], kind="stable").reset_index(drop=True)


# ---------------------------------------------------------------- command line

def _int_list(text: str) -> tuple[int, ...]:
    try:
        return tuple(int(x) for x in text.split(",") if x.strip())
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a comma-separated list of numbers"
                                         ) from None


def build_parser() -> argparse.ArgumentParser:
    """The parser of ``python -m mrta_opt.compare``."""
    from mrta_opt.core.commandline import Parser

    p = Parser(prog="python -m mrta_opt.compare", description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true",
                   help="cases 1-2, one seed, short limits (about a minute)")
    p.add_argument("--cases", type=_int_list, default=None, help="e.g. 1,2,3 (default 1-5)")
    p.add_argument("--seeds", type=_int_list, default=None, help="e.g. 0,1,2")
    p.add_argument("--methods", type=lambda s: tuple(m for m in s.split(",") if m),
                   default=None, help=f"default: {','.join(DEFAULT_METHODS + FIRE_METHODS)}")
    p.add_argument("--time-limit", type=float, default=None,
                   help="seconds for the warm-started MILP per instance")
    p.add_argument("--ortools-time-limit", type=float, default=None)
    p.add_argument("--ga-time-cap", type=float, default=None)
    p.add_argument("--n-jobs", type=int, default=1)
    p.add_argument("--out", default="results", help="output folder (default results/)")
    p.add_argument("--no-progress", action="store_true")
    return p


def config_from_args(a: argparse.Namespace) -> RunConfig:
    """Turn parsed arguments into a validated :class:`RunConfig`."""
    base = RunConfig.quick() if a.quick else None
    kw: dict[str, Any] = asdict(base) if base is not None else {}
    if base is None:
        have = set(available_methods())
        kw["methods"] = tuple(m for m in DEFAULT_METHODS + FIRE_METHODS if m in have)
    for arg, name in (("cases", "cases"), ("seeds", "seeds"), ("methods", "methods"),
                      ("time_limit", "milp_time_limit"),
                      ("ortools_time_limit", "ortools_time_limit"),
                      ("ga_time_cap", "ga_time_cap"), ("n_jobs", "n_jobs")):
        v = getattr(a, arg)
        if v is not None:
            kw[name] = v
    return RunConfig(**kw)


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``python -m mrta_opt.compare``; returns the exit status (130 when interrupted)."""
    a = build_parser().parse_args(argv)
    try:
        cfg = config_from_args(a)
        t0 = time.perf_counter()
        with interrupt.handling():
            df = run(cfg, out=a.out, progress=not a.no_progress)
    except InputError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except (RunInterrupted, KeyboardInterrupt) as e:
        # a KeyboardInterrupt here came while the tables were written: they are atomic
        if argv is None:  # the program, not a Python caller, who keeps its Ctrl-C
            interrupt.settle()
        print(e if isinstance(e, RunInterrupted) else "interrupted; rerun to resume",
              file=sys.stderr)
        return 130
    failed = df[df["status"].isin(["error", "hung", "crashed"])] if not df.empty else df
    print(f"{len(df)} rows in {time.perf_counter() - t0:.0f} s; "
          f"{len(failed)} failed; tables and figures in {a.out}/ (report.md)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
