"""A wheel install behaves like the checkout: it ships the fitted GA rule and the MMP weights.

The files are package data (``mrta_opt/models/``, read through importlib.resources). Before,
they were found through the source tree, so a wheel silently fell back to other defaults: a
120-task 8-robot ``clustered-ga --seed 3`` cost 4074.5 from a wheel and 4048.2 from a checkout.

The wheel is built offline from a copy of the working tree (setuptools builds in the source
folder, and the checkout must stay clean), installed with ``pip --target``, and run in a child
process whose only way to import ``mrta_opt`` is that folder.
"""

from __future__ import annotations

import importlib.util
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from mrta_opt import solve, uniform
from mrta_opt.blocks.ga.termination import default_rule
from mrta_opt.blocks.imitation.scenario import fire_instance

ROOT = Path(__file__).resolve().parents[1]

#: Run by the wheel-installed package: where its defaults come from (fast, nothing compiled).
DEFAULTS = """
import json, sys
import mrta_opt
from mrta_opt import solve
from mrta_opt.blocks.ga.termination import default_rule
from mrta_opt.blocks.imitation.scenario import fire_instance

rule, source = default_rule()
mmp = solve(fire_instance(10, 2, seed=0), "mmp")
json.dump({"file": mrta_opt.__file__, "rule": list(rule.coefficients), "termination": source,
           "weights_source": mmp.info["weights_source"], "weights": mmp.info["weights"]},
          sys.stdout)
"""

#: The solve that differed: 120 tasks, 8 robots, ``clustered-ga --seed 3`` (compiles the GA).
GA_SOLVE = """
import json, sys
import mrta_opt
from mrta_opt import solve, uniform

ga = solve(uniform(120, 8, seed=3), "clustered-ga", seed=3)
json.dump({"file": mrta_opt.__file__, "cost": ga.cost, "routes": ga.solution.routes,
           "termination": ga.info["termination"]}, sys.stdout)
"""


@pytest.fixture(scope="module")
def installed(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The folder a wheel of the working tree was installed into."""
    if importlib.util.find_spec("wheel") is None:  # setuptools < 70.1 needs it for bdist_wheel
        pytest.skip("building a wheel offline needs the 'wheel' package")
    tmp = tmp_path_factory.mktemp("wheel")
    src = tmp / "src"
    src.mkdir()
    for name in ("pyproject.toml", "README.md"):
        shutil.copy2(ROOT / name, src / name)
    shutil.copytree(ROOT / "mrta_opt", src / "mrta_opt",
                    ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
    _run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation",
          "--no-index", "-w", str(tmp / "dist"), str(src)])
    (wheel,) = (tmp / "dist").glob("mrta_opt-*.whl")
    target = tmp / "site"
    _run([sys.executable, "-m", "pip", "install", "--no-deps", "--no-index", "--target",
          str(target), str(wheel)])
    return target


def _run(cmd: list[str], **kwargs: Any) -> str:
    """``cmd``'s standard output; a failure shows its standard error."""
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=900, **kwargs)
    if out.returncode != 0:
        pytest.fail(f"{cmd[:5]} exited {out.returncode}:\n{out.stderr[-3000:]}")
    return out.stdout


def _run_installed(target: Path, cwd: Path, code: str) -> dict:
    """Run ``code`` with only ``target`` to import mrta_opt from; its JSON output."""
    env = {**os.environ, "PYTHONPATH": str(target)}
    got = json.loads(_run([sys.executable, "-c", code], cwd=cwd, env=env))
    assert Path(got["file"]).is_relative_to(target), "the child imported another mrta_opt"
    return got


def test_wheel_ships_the_rule_and_the_weights(installed: Path, tmp_path: Path) -> None:
    """The wheel reads its own copies of the checkout's files: the same rule and weights."""
    for name in ("ga_termination.json", "mmp_weights.json"):
        shipped = installed / "mrta_opt" / "models" / name
        assert shipped.is_file(), f"the wheel does not ship mrta_opt/models/{name}"
        assert shipped.read_bytes() == (ROOT / "mrta_opt" / "models" / name).read_bytes()
    got = _run_installed(installed, tmp_path, DEFAULTS)
    assert got["termination"] == "mrta_opt/models/ga_termination.json"
    assert got["weights_source"] == "mrta_opt/models/mmp_weights.json"

    rule, source = default_rule()
    assert (got["rule"], got["termination"]) == (list(rule.coefficients), source)
    mmp = solve(fire_instance(10, 2, seed=0), "mmp")
    assert (got["weights"], got["weights_source"]) == (list(mmp.info["weights"]),
                                                       mmp.info["weights_source"])


@pytest.mark.slow  # about 40 s: the child compiles the GA afresh
@pytest.mark.guard
def test_wheel_solves_as_the_checkout_does(installed: Path, tmp_path: Path) -> None:
    """The solve that differed (4074.5 from a wheel, 4048.2 here) now gives the same routes."""
    got = _run_installed(installed, tmp_path, GA_SOLVE)
    ga = solve(uniform(120, 8, seed=3), "clustered-ga", seed=3)
    assert ga.solution is not None
    assert got["termination"] == ga.info["termination"] == "mrta_opt/models/ga_termination.json"
    assert got["cost"] == ga.cost
    assert got["routes"] == [list(r) for r in ga.solution.routes]
