"""The command line of ``python -m mrta_opt.compare``: its flags, and the :class:`RunConfig` they
make. The value parsers (:func:`parse_ints`, :func:`parse_method_seconds`) serve the layouts
study's command line too.
"""

from __future__ import annotations

import argparse
from dataclasses import asdict
from typing import Any

from mrta_opt.core.errors import InputError
from mrta_opt.experiments.config import (
    DEFAULT_FIRE_METHODS,
    DEFAULT_METHODS,
    RunConfig,
    find_instances,
    optimises,
)
from mrta_opt.methods.registry import available_methods

__all__ = ["DESCRIPTION", "build_parser", "config_from_args", "parse_ints",
           "parse_method_seconds"]

#: The harness's one-line description (its ``--help`` heads with it).
DESCRIPTION = "``python -m mrta_opt.compare``: how good is the clustering method, really?"


def parse_ints(text: str) -> tuple[int, ...]:
    """``1,2,3`` as ``(1, 2, 3)`` (an argparse ``type``: a bad list is a one-line error)."""
    try:
        return tuple(int(x) for x in text.split(",") if x.strip())
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a comma-separated list of numbers"
                                         ) from None


def parse_method_seconds(text: str) -> dict[str, float]:
    """``NAME=S,NAME=S`` as ``{NAME: S}`` (a name may itself hold a colon: ``mymod:solve=5``;
    an argparse ``type``)."""
    out: dict[str, float] = {}
    for item in (x for x in text.split(",") if x.strip()):
        name, eq, secs = item.rpartition("=")
        try:
            if not (eq and name.strip()):
                raise ValueError
            out[name.strip()] = float(secs)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a list of METHOD=SECONDS"
                                             ) from None
    return out


def _names(text: str) -> tuple[str, ...]:
    """``a,b`` as ``("a", "b")``; ``none`` (or nothing) as ``()``."""
    if text.strip().lower() == "none":
        return ()
    return tuple(x.strip() for x in text.split(",") if x.strip())


def build_parser() -> argparse.ArgumentParser:
    """The parser of ``python -m mrta_opt.compare``."""
    from mrta_opt.core.commandline import Parser

    p = Parser(prog="python -m mrta_opt.compare", description=DESCRIPTION)
    p.add_argument("--quick", action="store_true",
                   help="cases 1-2, one seed, short limits (about a minute)")
    p.add_argument("--cases", type=parse_ints, default=None, help="e.g. 1,2,3 (default 1-5)")
    p.add_argument("--instances", default=None, metavar="DIR_OR_GLOB",
                   help="run on these instance files (JSON, TSPLIB .tsp; a folder or a glob "
                        "such as 'my/*.json') instead of the Table 1 cases")
    p.add_argument("--seeds", type=parse_ints, default=None,
                   help="e.g. 0,1,2 (on --instances they seed the methods only)")
    p.add_argument("--methods", type=lambda s: tuple(m for m in s.split(",") if m),
                   default=None,
                   help=f"registered names or module:function (default: "
                        f"{','.join(DEFAULT_METHODS + DEFAULT_FIRE_METHODS)}; on --instances "
                        f"{','.join(DEFAULT_METHODS)})")
    p.add_argument("--time-limit", type=float, default=None,
                   help="seconds for the warm-started MILP per instance")
    p.add_argument("--ortools-time-limit", type=float, default=None)
    p.add_argument("--ga-time-cap", type=float, default=None)
    p.add_argument("--time-limits", type=parse_method_seconds, default=None,
                   metavar="METHOD=S,...",
                   help="seconds for any method (mymod:solve=5); else its spec's default")
    p.add_argument("--n-jobs", type=int, default=1)
    p.add_argument("--workers", type=int, default=None,
                   help="worker processes (default 2, at most the cores; 1 with --n-jobs "
                        "other than 1): units of ortools and milp run beside each other, every "
                        "other unit alone; 1 runs them one after the other")
    p.add_argument("--allocation-layouts", type=_names, default=None, metavar="NAMES",
                   help="real layouts of the section 'MRTA allocation methods' (default "
                        "zi929,lu980; 'none': the Table 1 cases alone)")
    p.add_argument("--out", default="results", help="output folder (default results/)")
    p.add_argument("--no-progress", action="store_true")
    p.add_argument("--objective", default=None,
                   help="solve every instance under this objective: sum, makespan or "
                        "sum+makespan (weight 1); costs, bounds and gaps are then of it, and "
                        "the methods that refuse it are left out (default: the instances' own)")
    return p


def config_from_args(a: argparse.Namespace) -> RunConfig:
    """Turn parsed arguments into a validated :class:`RunConfig`."""
    if a.instances is not None and a.cases is not None:
        raise InputError("cases", f"is {','.join(map(str, a.cases))} with --instances; "
                                  "expected one of the two")
    base = RunConfig.quick() if a.quick else None
    kw: dict[str, Any] = asdict(base) if base is not None else {}
    have = {m for m in available_methods() if optimises(m, a.objective)}
    if a.objective is not None:
        kw["objective"] = a.objective
    if base is None or a.objective is not None:
        kw["methods"] = tuple(m for m in DEFAULT_METHODS + DEFAULT_FIRE_METHODS if m in have)
    if a.instances is not None:
        # the fire methods need fire instances (per-task size and health), which a user's file
        # is not as a rule: name them to run them
        kw["methods"] = tuple(m for m in DEFAULT_METHODS if m in have)
        kw["instances"] = find_instances(a.instances)
    for arg, name in (("cases", "cases"), ("seeds", "seeds"), ("methods", "methods"),
                      ("time_limit", "milp_time_limit"),
                      ("ortools_time_limit", "ortools_time_limit"),
                      ("ga_time_cap", "ga_time_cap"), ("time_limits", "time_limits"),
                      ("n_jobs", "n_jobs"), ("workers", "workers"),
                      ("allocation_layouts", "allocation_layouts")):
        v = getattr(a, arg)
        if v is not None:
            kw[name] = v
    return RunConfig(**kw)
