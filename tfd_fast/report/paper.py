"""``make paper``: every study of the paper, its tables and figures, and the claims report.

    python -m tfd_fast.report.paper [--studies studies] [--out results] [--jobs N] [--fresh]

One process runs all studies (so the JIT cache is loaded once and loky's workers are reused),
then, in the same workers, locates the peaks the report reads (<out>/<study>.peaks.parquet) and
draws every figure from the tables into <out>/figures/, and writes <out>/REPORT.md; then the
design studies (design_report.DESIGN_STUDIES, ``tfd optimize``) and <out>/DESIGN.md.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

# every table is made before any figure is drawn (the overlays of Figs. 12-16 read others)
PAPER_STUDIES = (
    "bare_blade",
    "conventional",
    "fig04",
    "fig05",
    "fig06",
    "fig07",
    "fig10",
    "fig11",
    "fig11_split",
    "fig12",
    "fig13",
    "fig14",
    "fig15",
    "fig16",
    # nonlinear modes of the Fig. 4 and Fig. 11 systems (issue 13)
    "fig04_modes",
    "fig11_modes",
)


# the studies whose peaks the report reads and whose curves Figs. 4 and 5 draw: their peaks
# are located on the curves (tfd_fast/peaks.py) into <out>/<study>.peaks.parquet
LOCATED = ("fig04", "fig05", "fig11", "fig16", "conventional")


def _finish(out, name, fresh):
    """Locate the peaks of one table (if the report reads them) and draw its figure."""
    from tfd_fast.report.peaks import peaks_table
    from tfd_fast.report.plots import plot_table

    table = Path(out) / f"{name}.parquet"
    if name in LOCATED:
        peaks_table(table, fresh=fresh)
    plot_table(table)
    return name


def run_paper(
    studies="studies", out="results", jobs=None, fresh=False, names=PAPER_STUDIES, log=print, design=None
):
    """Run, plot and report; returns {study: seconds} and the report's claim rows. design:
    also run the design studies and write DESIGN.md (None: where ``studies`` holds them)."""
    import joblib

    from tfd_fast.report.claims import write_report
    from tfd_fast.run.runner import RunError, run
    from tfd_fast.studies.study import load

    timings = {}
    for name in names:
        t0 = time.perf_counter()
        study = load(Path(studies) / f"{name}.yaml")
        try:
            summary = run(study, out, jobs=jobs, fresh=fresh)
        except RunError:
            # a table from another version of a paper study (or of the code): the paper's
            # own tables are remade rather than refused
            log(f"{name:<13} table made by other code or another version of the study: remade")
            summary = run(study, out, jobs=jobs, fresh=True)
        timings[name] = time.perf_counter() - t0
        log(
            f"{name:<13} {summary.points:>6} points, {summary.not_converged:>3} not converged, "
            f"{timings[name]:6.1f} s"
        )
    t0 = time.perf_counter()
    # one task per table, the slowest first, in the workers the runs started
    order = sorted(names, key=lambda n: n not in LOCATED)
    with joblib.parallel_config(backend="loky"):
        tasks = joblib.Parallel(n_jobs=jobs or os.cpu_count() or 1, return_as="generator_unordered")
        list(tasks(joblib.delayed(_finish)(out, name, fresh) for name in order))
    timings["(figures)"] = time.perf_counter() - t0
    if design is None:
        from tfd_fast.report.design_report import DESIGN_STUDIES

        design = all((Path(studies) / f"{n}.yaml").exists() for n in DESIGN_STUDIES)
    if design:  # before the report: its optimum-load claims read design_load's located optimum
        timings["(design)"] = _design(studies, out, jobs, log, fresh)
    t0 = time.perf_counter()
    path, rows = write_report(out, names=names)
    timings["(report)"] = time.perf_counter() - t0
    log(
        f"located peaks and figures {timings['(figures)']:.1f} s -> "
        f"{Path(out) / 'figures'}; report {timings['(report)']:.1f} s -> {path}"
    )
    return timings, rows


def _design(studies, out, jobs, log, fresh=False):
    """The design studies (tfd optimize; reused where unchanged) and results/DESIGN.md; their
    seconds in all."""
    from tfd_fast.report.design_report import run_design_studies, write_design_report

    t0 = time.perf_counter()
    per_study = run_design_studies(studies, out, jobs=jobs or os.cpu_count(), log=log, fresh=fresh)
    path = write_design_report(out, per_study)
    seconds = time.perf_counter() - t0
    log(f"design studies {seconds:.1f} s -> {path}")
    return seconds


def main(argv=None):
    p = argparse.ArgumentParser(prog="python -m tfd_fast.report.paper", description=__doc__)
    p.add_argument("--studies", default="studies")
    p.add_argument("--out", default="results")
    p.add_argument("--jobs", type=int, default=None)
    p.add_argument("--fresh", action="store_true", help="recompute every table")
    p.add_argument(
        "--no-design",
        action="store_true",
        help="only the paper's figures and REPORT.md, not the design studies",
    )
    args = p.parse_args(argv)
    t0 = time.perf_counter()
    try:
        timings, rows = run_paper(
            args.studies, args.out, args.jobs, args.fresh, design=False if args.no_design else None
        )
    except Exception as e:  # one line for the user; the tables written so far are kept
        print(f"paper: error: {e}", file=sys.stderr)
        return 2
    total = time.perf_counter() - t0
    held = sum(1 for r in rows if r["verdict"] == "confirmed")
    print(
        f"paper: {len(timings) - 2 - ('(design)' in timings)} studies, {held} of {len(rows)} claims confirmed, "
        f"{total:.1f} s in all -> {args.out}/"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
