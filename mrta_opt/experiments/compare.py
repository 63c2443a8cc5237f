"""``python -m mrta_opt.compare``: how good is the clustering method, really?

Runs the paper's Table 1 cases (or the user's instance files, ``--instances``) with every
method (or the user's, ``--methods nearest,mymod:solve``) in worker processes, and writes tidy
tables (CSV, Markdown, LaTeX) and figures to ``results/``. A unit whose time is a measurement
runs alone; the units of ``RunConfig.side_by_side`` (``ortools``, ``milp``: a cost or a bound at
a time limit) run beside each other, one a worker (``RunConfig.workers``). Each finished
(case or instance, seed, method) is cached under ``results/.cache/``: an interrupted run loses
nothing, and a rerun skips what is done. A method that crashes or hangs becomes a failure row.

The MILP runs last for each instance, warm-started from the best heuristic solution, so every
row of an instance on which the MILP found a bound gets a certified optimality gap
``(cost - best proven bound) / best proven bound``.

The pieces: where units run (:mod:`~mrta_opt.experiments.places`), the worker processes
(:mod:`~mrta_opt.experiments.worker`), the non-clustering GA's cap
(:mod:`~mrta_opt.experiments.ga_cap`), the cache (:mod:`~mrta_opt.experiments.cache`), what made
a row (:mod:`~mrta_opt.experiments.provenance`), the tidy table
(:mod:`~mrta_opt.experiments.table`), the command line (:mod:`~mrta_opt.experiments.arguments`)
and the report (:mod:`~mrta_opt.experiments.report`); this module runs them.
"""

from __future__ import annotations

import sys
import time
import traceback
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd

from mrta_opt.core import interrupt
from mrta_opt.core.errors import InputError
from mrta_opt.experiments.arguments import build_parser, config_from_args
from mrta_opt.experiments.cache import Cache, unit_key
from mrta_opt.experiments.config import DEFAULT_METHODS, RunConfig, UnitKey
from mrta_opt.experiments.ga_cap import ga_cap
from mrta_opt.experiments.places import Place, is_fire, places_of
from mrta_opt.experiments.provenance import code_fingerprint, machine, method_code, versions
from mrta_opt.experiments.table import tidy_table
from mrta_opt.experiments.worker import Worker, failure, run_unit

__all__ = ["DEFAULT_METHODS", "Place", "RunConfig", "RunInterrupted", "machine", "main", "run"]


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
        progress: bool = True, log: Callable[[str], None] | None = None,
        report: bool = True) -> pd.DataFrame:
    """Run the harness and return one row per (case or instance, seed, method).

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
    report
        Write the tables, figures and ``report.md`` to ``out`` (else only the cache: a caller
        writing its own report, such as :mod:`mrta_opt.experiments.layouts`).

    Raises
    ------
    InputError
        Before any unit runs, when an instance file cannot be read or ``out`` not written.
    RunInterrupted
        On a stop request (:mod:`mrta_opt.core.interrupt`; the command line turns Ctrl-C and
        SIGTERM into one): the unit running is abandoned, finished units stay cached, and no
        table is written.
    """
    from tqdm.auto import tqdm

    cfg = config or RunConfig()
    say = log or (lambda s: print(s, file=sys.stderr))
    places = places_of(cfg)  # first: a bad instance file is bad input, and nothing is written
    out_dir = Path(out) if out is not None else None
    if out_dir is not None:
        from mrta_opt.core.io import check_output_path

        # before the first unit, not when its row is cached: --out naming a file, or a folder
        # this process cannot write to, is bad input
        if out_dir.exists() and not out_dir.is_dir():
            raise InputError("out", f"{str(out_dir)!r} is a file; expected a folder")
        check_output_path(out_dir / ".cache" / "probe.json", field="out")
    cache = Cache(out_dir / ".cache") if out_dir is not None else None
    slots = cfg.worker_processes()
    units = _units(cfg, places, slots)
    libraries = versions()
    code = code_fingerprint(libraries)
    done: dict[UnitKey, dict[str, Any]] = {}
    pending = list(units)
    prepared: dict[UnitKey, _Prepared] = {}
    running: list[_Running] = []
    workers = [Worker() for _ in range(slots)]
    bar = tqdm(total=len(units), disable=not progress, unit="run", file=sys.stderr,
               dynamic_ncols=True)
    kept = 0
    try:
        if slots > 1:
            for w in workers:  # one after another, each answering before the next forks
                w.start()
        while pending or running:
            if interrupt.requested():
                raise RunInterrupted(kept, len(units))
            # a unit whose inputs are done gets its time limit, target and warm start, and is
            # looked up in the cache: a hit may make further units ready, hence the loop
            hit = True
            while hit:
                hit = False
                for u in [u for u in pending if u.key not in prepared and u.ready(done)]:
                    prepared[u.key] = prep = _prepare(cfg, u, done, code)
                    entry = (cache.get(prep.cache_key, u.place, u.seed, u.method)
                             if cache is not None else None)
                    if entry is not None:
                        done[u.key] = entry
                        pending.remove(u)
                        kept += 1
                        bar.update(1)
                        hit = True
            while len(running) < slots and (nxt := _pick(pending, prepared, running)) is not None:
                pending.remove(nxt)
                slot = min(set(range(slots)) - {r.slot for r in running})
                bar.set_description(f"{nxt.place.label} seed {nxt.seed} {nxt.method:<13}")
                running.append(_start(workers[slot], slot, cfg, nxt, prepared[nxt.key]))
            # in slices: the signal handler only sets a flag, and a unit may run for minutes
            wait([r.future for r in running if r.future is not None], timeout=_POLL_S,
                 return_when=FIRST_COMPLETED)
            for r in list(running):
                entry = _collect(workers[r.slot], r)
                if entry is None:
                    continue
                running.remove(r)
                if interrupt.requested():
                    raise RunInterrupted(kept, len(units))  # the unit's row is not kept
                if entry["row"].get("interrupted"):
                    # the worker alone was signalled: a cut-short row, recorded but not cached
                    workers[r.slot].kill()
                    entry["row"]["status"], entry["row"]["error"] = "interrupted", (
                        "the worker was interrupted; rerun to redo")
                elif cache is not None and entry["row"].get("status") != "error":
                    cache.put(prepared[r.unit.key].cache_key, entry)
                    kept += 1
                done[r.unit.key] = entry
                bar.update(1)
    except KeyboardInterrupt:  # a second Ctrl-C, or one outside interrupt.handling()
        for w in workers:
            w.kill()
        raise RunInterrupted(kept, len(units)) from None
    except RunInterrupted:
        for w in workers:
            w.kill()  # a unit may still be running: do not wait for it
        raise
    finally:
        bar.close()
        for w in workers:
            w.close()
    if cache is not None and cache.hits:
        say(f"resumed: {cache.hits} of {len(units)} runs were already done (cache in "
            f"{cache.folder})")
    # in the units' order, whatever order they finished in: the table and figures read it
    entries = {u.key: done[u.key] for u in units}
    df = tidy_table(entries, libraries)
    if out_dir is not None and report:
        from mrta_opt.experiments import allocation_section as section
        from mrta_opt.experiments.report import write_report

        allocation = fire = None
        if section.wanted(cfg):
            try:  # the real layouts' rows, run here (the harness's places are cases or files)
                layouts = section.layout_rows(cfg, out_dir / ".cache", code, progress, say)
            except KeyboardInterrupt:
                raise RunInterrupted(kept, len(units)) from None
            allocation = pd.concat([section.case_rows(df), layouts], ignore_index=True)
            fire = section.fire_rows(df, cfg)
        write_report(df, entries, out_dir, cfg, machine=machine(),
                     command=" ".join(["python -m mrta_opt.compare", *sys.argv[1:]]),
                     instances={p.name: p.instance for p in places if p.instance is not None},
                     allocation=allocation, allocation_fire=fire)
    return df


#: Seconds between two looks at the stop flag while units run in the workers.
_POLL_S = 0.1


@dataclass(frozen=True, eq=False)
class _Unit:
    """One (place, seed, method) of the run, the units whose rows it reads (``after``) and
    whether it must run alone (its time is a measurement)."""

    place: Place
    seed: int
    method: str
    after: tuple[UnitKey, ...]
    alone: bool
    warmed: bool

    @property
    def key(self) -> UnitKey:
        return (self.place.key, self.seed, self.method)

    def ready(self, done: dict[UnitKey, dict[str, Any]]) -> bool:
        return all(k in done for k in self.after)


def _units(cfg: RunConfig, places: list[Place], slots: int) -> list[_Unit]:
    """The run's units in the order a one-worker run takes them."""
    fire = [m for m in cfg.methods if is_fire(m)]
    routing = [m for m in cfg.methods if m not in fire]
    # warm-started methods last among the routing ones: they start from the best of the others
    warm = [m for m in routing if m in cfg.warm_started]
    order = [m for m in routing if m not in warm] + warm + fire
    out = []
    for p in places:
        for s in cfg.seeds:
            for i, m in enumerate(order):
                if m in warm:  # the cheapest of the routing rows before it
                    after = tuple((p.key, s, e) for e in order[:i] if e not in fire)
                elif m == "ga" and "clustered-ga" in order[:i]:  # the speedup's target
                    after = ((p.key, s, "clustered-ga"),)
                else:
                    after = ()
                out.append(_Unit(p, s, m, after, alone=slots == 1 or m not in cfg.side_by_side,
                                 warmed=m in warm))
    return out


@dataclass(frozen=True)
class _Prepared:
    """What a unit runs with, fixed once the units it reads are done."""

    time_limit: float | None
    extra: dict[str, Any]
    cache_key: str


def _prepare(cfg: RunConfig, u: _Unit, done: dict[UnitKey, dict[str, Any]],
             code: str) -> _Prepared:
    tl = cfg.time_limit_for(u.method)
    extra: dict[str, Any] = {}
    # the paper's speedup experiment: the non-clustering GA runs to the clustered cost
    if u.method == "ga" and u.after:
        row = done[u.after[0]]["row"]
        if row.get("cost") is not None:
            extra["target"] = row["cost"]
            extra["restart_after"] = cfg.ga_restart_after
            tl = ga_cap(cfg, u.place, row.get("runtime_s"))
    warm_cost = None
    if u.warmed:
        # in the units' order, so that a tie between two cheapest rows goes the same way
        cands = [e for e in (done[k] for k in u.after)
                 # a fire row's routes are of the fire instance, not of this one
                 if e["row"].get("scenario") != "fire" and e["routes"] is not None
                 and e["row"].get("checked")]
        if cands:
            best = min(cands, key=lambda e: e["row"]["cost"])
            extra["warm_start"] = best["routes"]
            warm_cost = round(best["row"]["cost"], 6)
    # the code and library fingerprint: a rerun after a change redoes the rows
    params = {"time_limit": tl, "n_jobs": cfg.n_jobs, "code": code,
              **{k: v for k, v in extra.items() if k != "warm_start"},
              "warm_cost": warm_cost if u.warmed else None}
    if (own_code := method_code(u.method)) is not None:
        params["method_code"] = own_code
    return _Prepared(tl, extra, unit_key(u.place, u.seed, u.method, params))


def _pick(pending: list[_Unit], prepared: dict[UnitKey, _Prepared],
          running: list[_Running]) -> _Unit | None:
    """The next unit to start beside ``running``, if any may: a unit that runs alone starts
    only on idle workers, and nothing starts beside it."""
    if any(r.unit.alone for r in running):
        return None
    ready = [u for u in pending if u.key in prepared]
    if not running:
        return next((u for u in ready if u.alone), ready[0] if ready else None)
    return next((u for u in ready if not u.alone), None)


@dataclass
class _Running:
    """A unit started in worker ``slot``; ``entry`` is set at once when it could not start."""

    unit: _Unit
    slot: int
    time_limit: float | None
    budget: float
    deadline: float
    future: Future[Any] | None = None
    entry: dict[str, Any] | None = None


def _start(worker: Worker, slot: int, cfg: RunConfig, u: _Unit, prep: _Prepared) -> _Running:
    tl = prep.time_limit
    budget = cfg.hang_factor * (tl or 10.0) + cfg.hang_grace_s
    r = _Running(u, slot, tl, budget, time.monotonic() + budget)
    try:
        r.future = worker.submit(run_unit, u.place, u.seed, u.method, tl, cfg.n_jobs,
                                 dict(prep.extra))
    except BrokenProcessPool:
        worker.kill()
        r.entry = failure(u.place, u.seed, u.method, tl, "the worker process died (crash)",
                          "crashed")
    return r


def _collect(worker: Worker, r: _Running) -> dict[str, Any] | None:
    """The unit's entry, a failure entry (it raised, crashed its worker or hung), or ``None``
    while it still runs."""
    u, tl = r.unit, r.time_limit
    if r.entry is not None or r.future is None:
        return r.entry
    if not r.future.done():
        if time.monotonic() < r.deadline:
            return None
        worker.kill()
        return failure(u.place, u.seed, u.method, tl, f"killed after {r.budget:.0f} s (hung)",
                       "hung")
    try:
        result: dict[str, Any] = r.future.result()
        return result
    except BrokenProcessPool:
        worker.kill()
        return failure(u.place, u.seed, u.method, tl, "the worker process died (crash)",
                       "crashed")
    except Exception as e:  # a method's own exception, raised in the worker
        return failure(u.place, u.seed, u.method, tl,
                       f"{type(e).__name__}: {e}\n{traceback.format_exc(limit=3)}")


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
