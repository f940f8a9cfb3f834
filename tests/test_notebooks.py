"""The notebooks run top to bottom on small tables made here by reduced studies, and are
committed without outputs."""

import re
from pathlib import Path

import nbformat
import pytest

from tfd_fast.run import runner
from tfd_fast.studies import study as st

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))
NEEDED = (
    "fig04",
    "fig05",
    "fig06",
    "fig07",
    "fig12",
    "conventional",
    "bare_blade",
    "design_space",
    "blade_tip_damper",
    "bladed_disk",
)


def coarse(text):
    text = re.sub(r"step: 0\.00(25|5)", "step: 0.04", text)
    return text.replace("step: 0.01}", "step: 0.03}")


@pytest.fixture(scope="module")
def small_results(tmp_path_factory):
    out = tmp_path_factory.mktemp("results")
    for name in NEEDED:
        path = out / f"{name}.yaml"
        path.write_text(coarse((ROOT / "studies" / f"{name}.yaml").read_text()))
        runner.run(st.load(path), out, jobs=1)
    return out


def test_there_are_notebooks():
    assert [p.name for p in NOTEBOOKS] == [
        "01-paper-results.ipynb",
        "02-design-space.ipynb",
        "03-joint-behaviour.ipynb",
        "04-your-own-structure.ipynb",
        "05-your-fe-model.ipynb",
    ]


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_committed_without_outputs(path):
    nb = nbformat.read(path, as_version=4)
    for cell in nb.cells:
        if cell.cell_type == "code":
            assert cell.outputs == [] and cell.execution_count is None, path.name


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_runs(path, small_results, monkeypatch):
    from nbclient import NotebookClient

    monkeypatch.setenv("TFD_RESULTS", str(small_results))
    nb = nbformat.read(path, as_version=4)
    NotebookClient(
        nb, timeout=600, kernel_name="python3", resources={"metadata": {"path": str(ROOT)}}
    ).execute()
    errors = [o for c in nb.cells for o in c.get("outputs", []) if o.get("output_type") == "error"]
    assert not errors


def test_missing_table_says_which_study_to_run(tmp_path):
    import tfd_fast as tfd

    with pytest.raises(FileNotFoundError, match=r"run `tfd run studies/fig11.yaml"):
        tfd.load_table(tmp_path, "fig11")
