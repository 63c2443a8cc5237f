"""The reproduction notebook runs top to bottom on a quick results folder."""

from __future__ import annotations

from pathlib import Path

import pytest

from mrta_opt.experiments.compare import RunConfig, run

NOTEBOOK = Path(__file__).resolve().parent.parent / "notebooks" / "reproduce.ipynb"


def test_reproduction_notebook_executes(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Every cell of notebooks/reproduce.ipynb runs without error on fresh harness output."""
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    cfg = RunConfig(cases=(1,), seeds=(0,), methods=("nearest", "ortools"),
                    ortools_time_limit=0.5)
    run(cfg, out=tmp_path, progress=False)
    monkeypatch.setenv("MRTA_OPT_RESULTS", str(tmp_path))
    nb = nbformat.read(NOTEBOOK, as_version=4)
    client = nbclient.NotebookClient(nb, timeout=600, kernel_name="python3",
                                     resources={"metadata": {"path": str(NOTEBOOK.parent)}})
    client.execute()
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])]
    assert not [o for o in outputs if o.get("output_type") == "error"]
    text = "".join(str(o.get("data", {}).get("text/plain", "")) for o in outputs)
    assert "nearest" in text and "ortools" in text
