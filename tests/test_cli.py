"""The command line: docs/PROBLEM.md's generate / solve / evaluate / plot contract, exit codes."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from mrta_opt.__main__ import main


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
