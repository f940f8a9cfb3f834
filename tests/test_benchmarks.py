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


@pytest.mark.slow
def test_compile_benchmark_writes_valid_results(tmp_path):
    p = subprocess.run(
        [sys.executable, "-m", "benchmarks", "--quick", "--results", str(tmp_path), "compile"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert p.returncode == 0, p.stderr[-2000:]
    data = json.loads((tmp_path / "compile.json").read_text())
    assert data["benchmark"] == "compile"


@pytest.mark.parametrize(
    "benchmarks", [pytest.param(QUICK, marks=pytest.mark.slow), DEFAULT], ids=["whole", "default"]
)
def test_quick_suite_writes_valid_results(tmp_path, benchmarks):
    p = subprocess.run(
        [sys.executable, "-m", "benchmarks", "--quick", "--results", str(tmp_path), *benchmarks],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert p.returncode == 0, p.stderr[-2000:]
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
