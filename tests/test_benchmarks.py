"""The benchmark suite runs in --quick mode and writes valid JSON and a summary. Timings are not
checked here (speed is shown by the suite, not by tests)."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


# the compile benchmark compiles every kernel in a fresh process with an empty cache (about
# 150 s on this machine): it runs with the slow tests
QUICK = ["engine", "hbm", "runner", "paper", "accuracy", "modes"]
# the default run checks the suite's mechanics on its three cheapest benchmarks (about 17 s);
# the whole quick suite (about 70 s: the paper benchmark reruns every study) runs with the slow
# tests
DEFAULT = ["engine", "hbm", "accuracy"]


def quick_run(tmp_path, *names, timeout):
    """python -m benchmarks --quick into tmp_path; asserts it succeeded."""
    p = subprocess.run(
        [sys.executable, "-m", "benchmarks", "--quick", "--results", str(tmp_path), *names],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=timeout,
    )
    assert p.returncode == 0, p.stderr[-2000:]


@pytest.mark.slow
@pytest.mark.timeout(1200)
def test_compile_benchmark_writes_valid_results(tmp_path):
    quick_run(tmp_path, "compile", timeout=900)
    data = json.loads((tmp_path / "compile.json").read_text())
    assert data["benchmark"] == "compile"


@pytest.mark.slow
@pytest.mark.timeout(1500)
def test_scale_benchmark_writes_valid_results(tmp_path):
    """The scale benchmark's mechanics on its quick cases (the baseline engine compiles from
    an empty cache: minutes): both engines' rows, every status ok, the figure written."""
    quick_run(tmp_path, "scale", timeout=1200)
    data = json.loads((tmp_path / "scale.json").read_text())
    assert len(data["this"]) == len(data["baseline"]) > 0
    assert all(r["hbm1_status"] == r["hbm5_status"] == "ok" for r in data["this"])
    assert (tmp_path / "scale.png").is_file()


@pytest.mark.parametrize(
    "benchmarks", [pytest.param(QUICK, marks=pytest.mark.slow), DEFAULT], ids=["whole", "default"]
)
def test_quick_suite_writes_valid_results(tmp_path, benchmarks):
    quick_run(tmp_path, *benchmarks, timeout=600)
    names = {f.stem for f in tmp_path.glob("*.json")}
    assert names >= set(benchmarks)
    for f in tmp_path.glob("*.json"):
        data = json.loads(f.read_text())
        assert data["benchmark"] == f.stem and data["command"].startswith("python -m benchmarks")
        assert {"cpu", "cores", "numba", "numpy", "commit"} <= set(data["machine"])
    engine = json.loads((tmp_path / "engine.json").read_text())
    assert engine["throughput"]["one_dof"]["seconds"]["median"] > 0
    summary = (tmp_path / "SUMMARY.md").read_text()
    for name in names:
        assert f"## {name}" in summary
    assert (tmp_path / "accuracy_cost.png").stat().st_size > 10_000
    # the recorded results are never overwritten by a quick run
    assert not any(
        "--quick" in json.loads(f.read_text()).get("command", "")
        for f in (ROOT / "benchmarks" / "results").glob("*.json")
    )


def test_the_paper_points_comparison_sees_one_changed_bit(tmp_path, monkeypatch, capsys):
    """benchmarks/paper_points.py (the 849-point check of a refactoring): two dumps of the same
    points compare equal; a field one ulp off in one point is found."""
    import numpy as np

    import tfd_fast as tfd
    from benchmarks import paper_points

    model = tfd.OneDof(m=1.0, c=0.01, k=0.9, f0=1.0, kd=0.1, mu_n0=1.0, mu_gamma=0.1)
    results = [("a", tfd.steady_state(model, 0.98)), ("b", tfd.steady_state(model, 1.0))]
    monkeypatch.setattr(paper_points, "points", lambda: iter(results))
    paper_points.dump(tmp_path / "a.npz")
    paper_points.dump(tmp_path / "b.npz")
    assert paper_points.compare(tmp_path / "a.npz", tmp_path / "b.npz") == 0
    moved = results[1][1]
    object.__setattr__(moved, "amp", float(np.nextafter(moved.amp, np.inf)))
    paper_points.dump(tmp_path / "c.npz")
    assert paper_points.compare(tmp_path / "a.npz", tmp_path / "c.npz") == 1
    assert "field amp: 1 points differ, first b" in capsys.readouterr().out
