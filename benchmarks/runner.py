"""The study runner: 2 jobs against 1 on a 10,000-point tunable grid, and (on request:
``python -m benchmarks runner_big``) the wall time and peak memory of a 1,000,000-point grid
against a 100,000-point one, memory summed over the `tfd run` process and its workers."""
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from tfd_fast import runner, study as st

from .common import stats, write

GRID = """\
study: scaling
model: tunable
params:
  m: 1.0
  c: 0.1
  k: 0.9
  f0: 1.0
  kd: 0.05
  kd1: 0.05
  md: {{tune: omega_b}}
  mu_n0: {{start: 0.5, stop: 5.0, num: {n_mu}}}
  mu_gamma: [0.01, 0.05, 0.1, 0.2]
  omega: {{start: 0.6, stop: 1.4, num: {n_omega}}}
"""


def _study(d, n_mu, n_omega):
    path = Path(d) / "scaling.yaml"
    path.write_text(GRID.format(n_mu=n_mu, n_omega=n_omega))
    return path


def scaling(repeats):
    """Median wall time of the same 10,000-point run with --jobs 1 and --jobs 2 (warm JIT cache;
    the first run of each also starts loky's worker processes, which later runs reuse)."""
    out = {}
    with tempfile.TemporaryDirectory() as d:
        s = st.load(_study(d, 25, 100))
        assert s.n_points == 10_000
        runner.run(s, Path(d) / "warm", jobs=1)   # compile once
        for jobs in (1, 2):
            ts = []
            for r in range(repeats):
                summary = runner.run(s, Path(d) / f"j{jobs}-{r}", jobs=jobs)
                ts.append(summary.seconds)
            out[f"jobs_{jobs}"] = stats(ts)
    out["points"] = 10_000
    out["speedup"] = out["jobs_1"]["median"] / out["jobs_2"]["median"]
    return out


def _tree_rss(pid):
    """Resident memory (bytes) of a process and all its descendants, from /proc."""
    children = {}
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/stat") as f:
                    ppid = int(f.read().rsplit(")", 1)[1].split()[1])
                children.setdefault(ppid, []).append(int(entry))
            except (OSError, ValueError, IndexError):
                pass
    total, todo = 0, [pid]
    while todo:
        p = todo.pop()
        todo += children.get(p, [])
        try:
            with open(f"/proc/{p}/status") as f:
                total += next(int(line.split()[1]) * 1024 for line in f if line.startswith("VmRSS"))
        except (OSError, StopIteration):
            pass
    return total


def big_run(n_mu, n_omega, jobs=2):
    with tempfile.TemporaryDirectory() as d:
        path = _study(d, n_mu, n_omega)
        t0 = time.perf_counter()
        proc = subprocess.Popen([sys.executable, "-m", "tfd_fast.cli", "run", str(path), "--out",
                                 str(Path(d) / "out"), "--jobs", str(jobs), "--quiet"],
                                stderr=subprocess.PIPE, text=True)
        peak = 0
        while proc.poll() is None:
            peak = max(peak, _tree_rss(proc.pid))
            time.sleep(0.2)
        seconds = time.perf_counter() - t0
        err = proc.stderr.read()
        if proc.returncode != 0:
            raise RuntimeError(err)
        size = sum(f.stat().st_size for f in (Path(d) / "out").rglob("*.parquet"))
    return {"points": n_mu * 4 * n_omega, "jobs": jobs, "seconds": seconds,
            "peak_rss_bytes": peak, "table_bytes": size, "summary": err.strip().splitlines()[-1]}


def run(quick=False):
    result = {"targets": {"speedup_2_jobs": 1.8}, "scaling": scaling(1 if quick else 5)}
    return write("runner", result), result


def run_big(quick=False):
    result = {"targets": {"peak_rss_bytes": 1e9, "seconds_1e6": 600},
              "grid_1e5": big_run(250, 100), "grid_1e6": big_run(2500, 100)}
    return write("runner_big", result), result


def summary(result):
    sc = result["scaling"]
    ok = "met" if sc["speedup"] >= 1.8 else "not met"
    return "\n".join([
        "| runner | measured | target | |", "|---|---|---|---|",
        f"| 10,000-point tunable grid, --jobs 1 (median wall) | {sc['jobs_1']['median']:.2f} s | | |",
        f"| same, --jobs 2 | {sc['jobs_2']['median']:.2f} s (first run, starting the "
        f"workers: {sc['jobs_2']['max']:.2f} s) | | |",
        f"| speed-up, 2 jobs over 1 | {sc['speedup']:.2f}x | 1.8x | {ok} |"])


def summary_big(result):
    rows = ["| big grids (`tfd run --jobs 2`) | wall time | peak memory (all processes) | "
            "table on disk |", "|---|---|---|---|"]
    for key in ("grid_1e5", "grid_1e6"):
        g = result[key]
        rows.append(f"| {g['points']:,} points | {g['seconds']:.0f} s | "
                    f"{g['peak_rss_bytes'] / 2**20:.0f} MiB | {g['table_bytes'] / 2**20:.0f} MiB |")
    g = result["grid_1e6"]
    rows.append(f"\nTargets: 1e6 points in <= 600 s ({'met' if g['seconds'] <= 600 else 'not met'}), "
                f"memory flat and under 1 GB ({'met' if g['peak_rss_bytes'] < 1e9 else 'not met'}).")
    return "\n".join(rows)


class _Big:
    run = staticmethod(run_big)
    summary = staticmethod(summary_big)


big = _Big()
