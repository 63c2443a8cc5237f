"""Small shared instances for the tests."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from mrta_opt import Instance, paper_case, uniform
from mrta_opt.methods import registry


@pytest.fixture(autouse=True)
def _methods_registered_by_a_test_are_removed_after_it() -> Iterator[None]:
    """A method a test registers lives for that test only, so no test sees another's."""
    before = set(registry._REGISTERED)
    yield
    for name in set(registry._REGISTERED) - before:
        registry.unregister(name)


@pytest.fixture(scope="session")
def case1() -> Instance:
    """The paper's Table 1 case 1 (20 tasks, 4 robots), seed 0, default cap."""
    return paper_case(1, 0)


@pytest.fixture(scope="session")
def tiny() -> Instance:
    """7 tasks, 2 robots, cap 4: small enough for brute force."""
    return uniform(7, 2, seed=3, max_tasks_per_robot=4)


@pytest.fixture(scope="session")
def line() -> Instance:
    """One robot at the origin and three tasks on the x axis, hand-checkable."""
    return Instance(robots=[[0.0, 0.0]], tasks=[[1.0, 0.0], [3.0, 0.0], [2.0, 0.0]])


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Mark what a test does that costs time: ``notebook`` (tests/test_notebook.py executes the
    notebook) and ``subprocess`` (its code starts a child Python, ``subprocess`` or
    ``sys.executable``), so ``-m 'not subprocess'`` gives a quick in-process run."""
    import inspect

    for item in items:
        fn = getattr(item, "function", None)
        if fn is None:
            continue
        if item.path.name == "test_notebook.py":
            item.add_marker(pytest.mark.notebook)
        try:
            src = inspect.getsource(fn)
        except (OSError, TypeError):
            continue
        if "subprocess" in src or "sys.executable" in src or "_signal_when_solving" in src:
            item.add_marker(pytest.mark.subprocess)


def _numba_cache_is_empty() -> bool:
    """Whether numba's cache holds no kernel of the package yet (a clean clone)."""
    root = os.environ.get("NUMBA_CACHE_DIR") or str(Path(__file__).parents[1] / "mrta_opt")
    return next(Path(root).rglob("*.nbi"), None) is None


def pytest_sessionstart(session: pytest.Session) -> None:
    """On a clean clone under ``pytest -n N``, compile the numba kernels once, in N processes,
    before the workers start (tests/_warm.py says why). This hook runs before xdist's, which
    starts the workers."""
    config = session.config
    workers = getattr(config.option, "numprocesses", None)
    if hasattr(config, "workerinput") or not isinstance(workers, int) or workers < 2:
        return
    if not _numba_cache_is_empty():
        return
    t0 = time.perf_counter()
    warm = Path(__file__).with_name("_warm.py")
    procs = [subprocess.Popen([sys.executable, str(warm), str(k), str(workers)],
                              stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
             for k in range(workers)]
    failed = [err.strip().splitlines()[-1:] for p in procs
              for _, err in [p.communicate()] if p.returncode != 0]
    reporter = config.pluginmanager.get_plugin("terminalreporter")
    if reporter is not None:
        note = f"; a part failed ({failed}), its tests compile as they go" if failed else ""
        reporter.write_line(f"numba kernels compiled in {time.perf_counter() - t0:.0f} s by "
                            f"{workers} processes before the workers start{note}")
