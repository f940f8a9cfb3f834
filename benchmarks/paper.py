"""`make paper`'s figure studies with a warm JIT cache: every study recomputed (--fresh) into a
scratch folder, wall time in all and per study, against DESIGN section 5's 20 s on 2 cores. The
design studies that make paper runs after them (results/DESIGN.md) are not part of the target.
Without them its report confirms one claim more than `make paper`'s (9 of 15 against 8): the
optimum-load claim of Fig. 5 then reads the sampled loads (lowest at 2, confirmed), not the
optimum design_load locates (2.37, beyond the paper's 1-2: partly)."""

import re
import subprocess
import sys
import tempfile
import time

from .common import ROOT, write


def run(quick=False):
    with tempfile.TemporaryDirectory() as d:
        cmd = [
            sys.executable,
            "-m",
            "tfd_fast.report.paper",
            "--studies",
            str(ROOT / "studies"),
            "--out",
            d,
            "--fresh",
            "--no-design",
        ]  # the design studies: benchmarks design
        if not quick:  # quick: one pass only, whatever state the JIT cache is in
            subprocess.run(cmd, check=True, capture_output=True, cwd=ROOT)  # warm the cache
        t0 = time.perf_counter()
        p = subprocess.run(cmd, check=True, capture_output=True, text=True, cwd=ROOT)
        seconds = time.perf_counter() - t0
    per_study = {
        m.group(1): float(m.group(2))
        for m in re.finditer(r"^(\S+)\s+\d+ points,.*?([\d.]+) s$", p.stdout, re.M)
    }
    figures = float(re.search(r"figures ([\d.]+) s", p.stdout).group(1))
    result = {
        "targets": {"seconds": 20.0},
        "seconds": seconds,
        "per_study": per_study,
        "figures_seconds": figures,
        "summary_line": p.stdout.strip().splitlines()[-1],
    }
    return write("paper", result), result


def summary(result):
    slowest = max(result["per_study"], key=result["per_study"].get)
    ok = "met" if result["seconds"] <= 20 else "not met"
    compute = sum(result["per_study"].values())
    return "\n".join(
        [
            "| make paper (warm JIT cache, every table recomputed) | measured | target | |",
            "|---|---|---|---|",
            f"| wall time, all {len(result['per_study'])} studies, located peaks, figures and report | {result['seconds']:.1f} s | 20 s | {ok} |",
            f"| of which the studies' computation | {compute:.1f} s (slowest: {slowest}, "
            f"{result['per_study'][slowest]:.1f} s) | | |",
            f"| of which locating the report's peaks and drawing {len(result['per_study'])} figures (PNG and SVG; "
            f"in the run's 2 workers) | {result['figures_seconds']:.1f} s | | |",
            "",
            f"`{result['summary_line']}`",
        ]
    )
