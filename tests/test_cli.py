"""The command line: docs/PROBLEM.md's generate / solve / evaluate / plot contract, exit codes."""

from __future__ import annotations

import json
import subprocess
import sys
import warnings
from pathlib import Path

import pytest

from mrta_opt.cli import main


@pytest.fixture()
def inst_file(tmp_path: Path) -> Path:
    p = tmp_path / "i.json"
    assert main(["generate", "--tasks", "20", "--robots", "4", "--seed", "0", "-o", str(p)]) == 0
    return p


def test_generate_solve_evaluate_end_to_end(tmp_path: Path, inst_file: Path, capsys) -> None:
    """generate, then solve --method nearest, then evaluate: all succeed and agree on cost."""
    sol = tmp_path / "s.json"
    assert main(["solve", str(inst_file), "--method", "nearest", "-o", str(sol)]) == 0
    data = json.loads(sol.read_text())
    assert data["status"] == "feasible" and data["method"] == "nearest"
    assert len(data["routes"]) == 4
    capsys.readouterr()
    assert main(["evaluate", str(inst_file), str(sol), "--json"]) == 0
    ev = json.loads(capsys.readouterr().out)
    assert ev["feasible"] and ev["cost"] == pytest.approx(data["cost"])


def test_evaluate_prints_the_file_cost_exactly(tmp_path: Path, capsys) -> None:
    """On a micro-scale instance the printed cost and makespan read back as the file's floats."""
    inst = tmp_path / "i.json"
    inst.write_text(json.dumps({"robots": [[1e-6, -1e-6], [-1e-6, 1e-6]],
                                "tasks": [[1e-6, 1e-6], [0, 0], [-1e-6, -1e-6], [5e-7, 5e-7]]}))
    sol = tmp_path / "s.json"
    assert main(["solve", str(inst), "--method", "nearest", "-o", str(sol)]) == 0
    data = json.loads(sol.read_text())
    capsys.readouterr()
    assert main(["evaluate", str(inst), str(sol)]) == 0
    lines = dict(line.split(": ", 1) for line in capsys.readouterr().out.splitlines())
    assert float(lines["cost"]) == data["cost"] and float(lines["makespan"]) == data["makespan"]

def test_generate_cap_options(tmp_path: Path) -> None:
    """--max-tasks-per-robot takes a number or 'none'."""
    p = tmp_path / "i.json"
    main(["generate", "--tasks", "10", "--robots", "2", "--max-tasks-per-robot", "7", "-o", str(p)])
    assert json.loads(p.read_text())["max_tasks_per_robot"] == 7
    main(["generate", "--tasks", "10", "--robots", "2", "--max-tasks-per-robot", "none",
          "-o", str(p)])
    assert json.loads(p.read_text())["max_tasks_per_robot"] is None


def test_corrupted_instance_exit_2_and_no_output(tmp_path: Path, inst_file: Path, capsys) -> None:
    """A corrupted instance: exit 2, one line on stderr naming the problem, no solution file."""
    inst_file.write_text(inst_file.read_text()[:50])
    sol = tmp_path / "s.json"
    assert main(["solve", str(inst_file), "--method", "nearest", "-o", str(sol)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "not valid JSON" in err and str(inst_file) in err
    assert not sol.exists()


def test_infeasible_cap_exit_2(tmp_path: Path, capsys) -> None:
    """An impossible cap is refused at generate time with exit 2 and no file."""
    p = tmp_path / "i.json"
    rc = main(["generate", "--tasks", "10", "--robots", "2", "--max-tasks-per-robot", "3",
               "-o", str(p)])
    assert rc == 2 and not p.exists()
    assert "no solution exists" in capsys.readouterr().err


def test_unknown_method_exit_2(tmp_path: Path, inst_file: Path, capsys) -> None:
    """An unknown method name is bad input."""
    sol = tmp_path / "s.json"
    assert main(["solve", str(inst_file), "--method", "magic", "-o", str(sol)]) == 2
    assert "method: is 'magic'" in capsys.readouterr().err
    assert not sol.exists()


def test_bad_arguments_exit_2(tmp_path: Path) -> None:
    """argparse errors (a negative seed, a missing flag) also exit 2."""
    with pytest.raises(SystemExit) as info:
        main(["generate", "--tasks", "5", "--robots", "2", "--seed", "-1", "-o", "x.json"])
    assert info.value.code == 2
    with pytest.raises(SystemExit) as info:
        main(["solve", "x.json", "-o", "y.json"])
    assert info.value.code == 2


def test_evaluate_infeasible_exit_1(tmp_path: Path, inst_file: Path, capsys) -> None:
    """evaluate exits 1 on a well-formed but infeasible solution and says why."""
    sol = tmp_path / "s.json"
    sol.write_text(json.dumps({"routes": [[0, 1], [], [], []]}))
    assert main(["evaluate", str(inst_file), str(sol)]) == 1
    assert "not assigned" in capsys.readouterr().out


def test_evaluate_malformed_solution_exit_2(tmp_path: Path, inst_file: Path) -> None:
    """A route with an unknown task index is a malformed file: exit 2."""
    sol = tmp_path / "s.json"
    sol.write_text(json.dumps({"routes": [[99], [], [], []]}))
    assert main(["evaluate", str(inst_file), str(sol)]) == 2


def test_plot_writes_a_png(tmp_path: Path, inst_file: Path) -> None:
    """plot draws the routes to a PNG file."""
    sol, png = tmp_path / "s.json", tmp_path / "s.png"
    main(["solve", str(inst_file), "--method", "nearest", "-o", str(sol)])
    assert main(["plot", str(inst_file), str(sol), "-o", str(png)]) == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_python_dash_m_entry_point(tmp_path: Path) -> None:
    """`python -m mrta_opt` runs as a process and returns the documented exit codes."""
    bad = tmp_path / "bad.json"
    bad.write_bytes(b"")
    proc = subprocess.run([sys.executable, "-m", "mrta_opt", "evaluate", str(bad), str(bad)],
                          capture_output=True, text=True, check=False)
    assert proc.returncode == 2
    assert proc.stderr.strip().endswith("file: is empty")


# ---------------------------------------------------------------- issue 13: reliability

def _one_error_line(capsys, fragment: str) -> str:
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and fragment in err, err
    return err


def test_an_instance_whose_cost_overflows_exits_2(tmp_path: Path, capsys) -> None:
    """Coordinates near 1e308: every leg finite but the total not. Exit 2 naming tasks, no
    file, and never a cost of inf, for any method (one robot or two)."""
    for robots in ([[0, 0]], [[0, 0], [0, 0]]):
        inst = tmp_path / "big.json"
        inst.write_text(json.dumps({"robots": robots, "tasks": [[1e308, 0], [0, 1e308]],
                                    "max_tasks_per_robot": 1 if len(robots) == 2 else None}))
        for method in ("nearest", "milp"):
            sol = tmp_path / "s.json"
            assert main(["solve", str(inst), "--method", method, "-o", str(sol)]) == 2
            err = _one_error_line(capsys, "tasks: ")
            assert "inf" not in err.replace("more than", "") and not sol.exists()


@pytest.mark.parametrize("where", ["missing_folder", "folder_as_name", "read_only_folder"])
def test_a_model_file_that_cannot_be_written_exits_2(tmp_path: Path, inst_file: Path,
                                                     where: str, capsys) -> None:
    """--write-model to a missing folder, a directory, or a read-only folder: exit 2 before
    the solve, naming write_model, and no solution file."""
    import os

    (tmp_path / "adir.lp").mkdir()
    (tmp_path / "ro").mkdir()
    (tmp_path / "ro").chmod(0o555)
    if where == "read_only_folder" and os.access(tmp_path / "ro", os.W_OK):
        pytest.skip("this user may write to a read-only folder (root)")
    model = {"missing_folder": tmp_path / "nodir" / "m.lp", "folder_as_name": tmp_path / "adir.lp",
             "read_only_folder": tmp_path / "ro" / "m.lp"}[where]
    sol = tmp_path / "s.json"
    rc = main(["solve", str(inst_file), "--method", "milp", "--time-limit", "5",
               "--write-model", str(model), "-o", str(sol)])
    assert rc == 2 and not sol.exists()
    _one_error_line(capsys, "write_model: ")


def test_writemodel_failing_inside_highs_is_an_error(tmp_path: Path, inst_file: Path,
                                                     monkeypatch, capsys) -> None:
    """Should HiGHS' own writer fail after the solve, its status is read: exit 2, not 0 with
    info.model_file naming a file that does not exist."""
    import highspy

    monkeypatch.setattr(highspy.Highs, "writeModel", lambda self, path: highspy.HighsStatus.kError)
    engine = ["--option", "engine=highs"]
    sol = tmp_path / "s.json"
    rc = main(["solve", str(inst_file), "--method", "milp", "--time-limit", "10", *engine,
               "--write-model", str(tmp_path / "m.lp"), "-o", str(sol)])
    assert rc == 2 and not sol.exists()
    _one_error_line(capsys, "could not write the model")


def test_no_solution_writes_nothing_and_keeps_the_old_file(tmp_path: Path, capsys) -> None:
    """A limit hit before any solution: exit 1, one status line on stderr (no cvxpy warnings),
    nothing on stdout, and the previous output file untouched."""
    inst = tmp_path / "i.json"
    assert main(["generate", "--tasks", "100", "--robots", "4", "-o", str(inst)]) == 0
    sol = tmp_path / "ns.json"
    sol.write_text("previous\n")
    capsys.readouterr()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        rc = main(["solve", str(inst), "--method", "assignment", "--time-limit", "0.001",
                   "-o", str(sol)])
    captured = capsys.readouterr()
    assert rc == 1 and captured.out == "" and sol.read_text() == "previous\n"
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("no solution: assignment: no_solution")
    assert "nothing written" in lines[0] and not caught


@pytest.mark.parametrize("what", ["instance", "solution"])
def test_json_nested_100000_deep_exits_2(tmp_path: Path, inst_file: Path, what: str,
                                         capsys) -> None:
    """A file of 100,000 nested arrays: exit 2 with one line, for solve and for evaluate."""
    deep = tmp_path / "deep.json"
    deep.write_text("[" * 100_000 + "]" * 100_000)
    if what == "instance":
        args = ["solve", str(deep), "--method", "nearest", "-o", str(tmp_path / "s.json")]
    else:
        args = ["evaluate", str(inst_file), str(deep)]
    assert main(args) == 2
    _one_error_line(capsys, "too deeply")


@pytest.mark.parametrize(("text", "field"), [
    ("DIMENSION : five\nEDGE_WEIGHT_TYPE : EUC_2D\n", "DIMENSION"),
    ("DIMENSION : 3\nEDGE_WEIGHT_TYPE : XRAY1\n", "EDGE_WEIGHT_TYPE"),
    (None, "file"),
])
def test_bad_tsplib_files_exit_2(tmp_path: Path, text: str | None, field: str,
                                 capsys) -> None:
    """A non-numeric DIMENSION, an XRAY1 file and a folder named x.tsp: exit 2 naming the
    field."""
    tsp = tmp_path / "x.tsp"
    if text is None:
        tsp.mkdir()
    else:
        tsp.write_text("NAME : x\nTYPE : TSP\n" + text
                       + "NODE_COORD_SECTION\n1 0 0\n2 1 1\n3 2 2\nEOF\n")
    assert main(["solve", str(tsp), "--method", "nearest", "-o", str(tmp_path / "s.json")]) == 2
    _one_error_line(capsys, f"{field}: ")


def test_n_jobs_past_the_cores_is_clamped_and_said_once(tmp_path: Path, inst_file: Path,
                                                        capsys) -> None:
    """--n-jobs 5 and threads=1024 on this machine: one note on stderr, and the run uses at
    most the cores there are (HiGHS no longer aborts the process)."""
    from mrta_opt.core.workers import cores, n_workers

    sol = tmp_path / "s.json"
    rc = main(["solve", str(inst_file), "--method", "assignment", "--n-jobs", str(cores() + 3),
               "--option", "threads=1024", "-o", str(sol)])
    assert rc == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"note: --n-jobs {cores() + 3} and threads 1024 are more than the {cores()} "
                   f"cores available; using {cores()}"]
    assert json.loads(sol.read_text())["info"]["threads"] == cores()
    assert n_workers(10**6) == cores() and n_workers(-1) == cores() and n_workers(1) == 1


def test_generate_past_the_machines_memory_exits_2(tmp_path: Path, capsys) -> None:
    """--tasks 10**12 asks for terabytes: exit 2, one line with both sizes, no file."""
    out = tmp_path / "g.json"
    for scenario in ("uniform", "fire"):
        assert main(["generate", "--tasks", "1000000000000", "--robots", "4", "--scenario",
                     scenario, "-o", str(out)]) == 2
        err = _one_error_line(capsys, "of memory this machine has")
        assert "TB" in err and "1000000000000" in err and not out.exists()


def test_a_distance_matrix_past_the_memory_is_an_input_error(monkeypatch) -> None:
    """An instance the machine holds, but not its N_t x N_t matrix: InputError with the sizes
    when a method asks for the matrix (OR-Tools' routing model is built on it), not a
    MemoryError."""
    from mrta_opt import InputError, solve, uniform
    from mrta_opt.core import memory

    monkeypatch.setattr(memory, "machine_memory", lambda: 2**30)
    inst = uniform(10_000, 2, seed=0)
    with pytest.raises(InputError, match=r"10000 x 10000 distances.*2.2 GB.*1.0 GB") as info:
        solve(inst, "ortools", time_limit=1.0)
    assert info.value.field == "tasks"


def test_output_path_is_checked_before_the_solve(tmp_path: Path, inst_file: Path,
                                                 capsys) -> None:
    """-o naming the input, a folder, or a path below a file: exit 2 at once (the solve never
    starts), and the input is untouched."""
    before = inst_file.read_bytes()
    (tmp_path / "d").mkdir()
    for out, fragment in ((inst_file, "is the input file"), (tmp_path / "d", "is a folder"),
                          (inst_file / "s.json", "not a folder")):
        rc = main(["solve", str(inst_file), "--method", "ortools", "--time-limit", "30",
                   "-o", str(out)])
        assert rc == 2
        _one_error_line(capsys, fragment)
    assert inst_file.read_bytes() == before


def test_a_symlinked_output_is_written_through(tmp_path: Path, inst_file: Path) -> None:
    """-o that is a symlink: the target gets the solution and the link stays a link."""
    target = tmp_path / "real.json"
    target.write_text("{}")
    link = tmp_path / "link.json"
    link.symlink_to(target)
    assert main(["solve", str(inst_file), "--method", "nearest", "-o", str(link)]) == 0
    assert link.is_symlink() and json.loads(target.read_text())["method"] == "nearest"


def _claims(tmp_path: Path, inst_file: Path, **changes: object) -> Path:
    sol = tmp_path / "s.json"
    main(["solve", str(inst_file), "--method", "nearest", "-o", str(sol)])
    data = json.loads(sol.read_text())
    data.update(changes)
    sol.write_text(json.dumps(data))
    return sol


def test_evaluate_checks_the_files_claims(tmp_path: Path, inst_file: Path, capsys) -> None:
    """The issue's file (cost 1.0, bound 99999, optimal) fails with exit 1 and one line per
    false claim: the cost, the bound above the true cost, and optimal without a proof."""
    sol = _claims(tmp_path, inst_file, cost=1.0, lower_bound=99999.0, status="optimal")
    capsys.readouterr()
    assert main(["evaluate", str(inst_file), str(sol)]) == 1
    claims = [ln for ln in capsys.readouterr().out.splitlines() if ln.startswith("false claim")]
    assert len(claims) == 3
    assert "cost is 1.0 in the file" in claims[0]
    assert "lower_bound 99999.0 is above" in claims[1]
    assert "status is optimal" in claims[2]


@pytest.mark.parametrize(("changes", "ok"), [
    ({}, True),
    ({"cost": None, "makespan": None}, True),  # not claimed, nothing to check
    ({"makespan": 1.0}, False),
    ({"status": "optimal", "lower_bound": None}, False),
    ({"status": "bogus"}, False),
    ({"status": "no_solution"}, False),
])
def test_evaluate_claims_one_at_a_time(tmp_path: Path, inst_file: Path, changes: dict,
                                       ok: bool, capsys) -> None:
    """Each claim on its own: a true file passes; a wrong makespan, an unproven optimal, an
    unknown status or 'no_solution' with routes fail (exit 1, listed in --json too)."""
    sol = _claims(tmp_path, inst_file, **changes)
    capsys.readouterr()
    assert main(["evaluate", str(inst_file), str(sol), "--json"]) == (0 if ok else 1)
    out = json.loads(capsys.readouterr().out)
    assert out["claims_hold"] is ok and len(out["false_claims"]) == (0 if ok else 1)


def test_evaluate_accepts_a_true_optimal_claim(tmp_path: Path, inst_file: Path, capsys) -> None:
    """A milp file claiming optimal with its bound passes; the same routes with a bound 1%
    below the cost do not (optimal means within 1e-4)."""
    sol = tmp_path / "s.json"
    assert main(["solve", str(inst_file), "--method", "milp", "--time-limit", "20",
                 "-o", str(sol)]) == 0
    data = json.loads(sol.read_text())
    assert data["status"] == "optimal"
    capsys.readouterr()
    assert main(["evaluate", str(inst_file), str(sol)]) == 0
    data["lower_bound"] = data["cost"] * 0.99
    sol.write_text(json.dumps(data))
    assert main(["evaluate", str(inst_file), str(sol)]) == 1


def test_assignment_writes_its_model_file(tmp_path: Path, inst_file: Path) -> None:
    """--write-model with assignment: the file exists afterwards and info names it."""
    model, sol = tmp_path / "m.lp", tmp_path / "s.json"
    assert main(["solve", str(inst_file), "--method", "assignment", "--write-model", str(model),
                 "-o", str(sol)]) == 0
    assert model.stat().st_size > 0
    assert json.loads(sol.read_text())["info"]["model_file"] == str(model)


def test_dask_local_gives_the_same_routes_as_one_process(tmp_path) -> None:
    """``solve --dask local``: the GA stage runs on a LocalCluster of processes, same routes."""
    pytest.importorskip("dask.distributed")
    from mrta_opt.cli import main as cli

    inst = tmp_path / "i.json"
    assert cli(["generate", "--tasks", "60", "--robots", "5", "--seed", "1", "-o", str(inst)]) == 0
    # clustered-ls in regions sends them to Dask too
    for method, extra in (("clustered-ga", []), ("clustered-ls", []),
                          ("clustered-ls", ["--option", "regions=2"])):
        one, dask = tmp_path / f"{method}-1.json", tmp_path / f"{method}-d.json"
        assert cli(["solve", str(inst), "--method", method, "--seed", "3", *extra,
                    "-o", str(one)]) == 0
        assert cli(["solve", str(inst), "--method", method, "--seed", "3", *extra,
                    "--dask", "local", "--n-jobs", "2", "-o", str(dask)]) == 0
        assert json.loads(one.read_text())["routes"] == json.loads(dask.read_text())["routes"]


def test_dask_for_a_method_without_per_cluster_work_is_refused(tmp_path, capsys) -> None:
    from mrta_opt.cli import main as cli

    inst = tmp_path / "i.json"
    cli(["generate", "--tasks", "6", "--robots", "2", "-o", str(inst)])
    out = tmp_path / "o.json"
    assert cli(["solve", str(inst), "--method", "nearest", "--dask", "local",
                "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith("error: dask: ") and "clustered-ga" in err[-1]
    assert not out.exists()
