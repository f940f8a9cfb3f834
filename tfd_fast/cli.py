"""The ``tfd`` command: run a study, summarise a table.

    tfd run STUDY.yaml [--out DIR] [--jobs N] [--backend threads|loky|dask] [--scheduler ADDRESS] [--fresh]
                       [--max-points N]
    tfd show TABLE.parquet
    tfd plot TABLE.parquet [--out FILE]
    tfd report [RESULTS]
    tfd optimize DESIGN.yaml [--out DIR] [--jobs N] [--backend loky|dask] [--scheduler ADDRESS]
    tfd warmup [--jobs N]
    tfd --version

Every failure is one line on stderr and an exit status (EXIT_STATUS, the README's "When things go
wrong"): bad input stops before any work with status 2.
"""

import argparse
import os
import sys

from tfd_fast import __version__

EXIT_BAD_INPUT = 2
EXIT_ENVIRONMENT = 3
EXIT_BUSY = 4
EXIT_INTERRUPTED = 130
EXIT_STATUS = {
    0: "done (points that did not converge say so in their status column)",
    EXIT_BAD_INPUT: "bad input: the study, an option, a grid above --max-points, a table folder "
    "of another study or holding files tfd did not write; nothing was changed",
    EXIT_ENVIRONMENT: "the machine: --out is a file, a folder that cannot be written, a full "
    "disk, a Dask scheduler out of reach; finished chunks are kept",
    EXIT_BUSY: "another tfd run holds the table's lock; nothing was changed",
    EXIT_INTERRUPTED: "interrupted (Ctrl-C); finished chunks are kept",
}


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        self.print_usage(sys.stderr)
        print(f"tfd: error: {message}", file=sys.stderr)
        sys.exit(EXIT_BAD_INPUT)


def _parser():
    p = _Parser(prog="tfd", description="Steady-state friction-damper studies (tfd-fast).")
    p.add_argument("--version", action="version", version=f"tfd-fast {__version__}")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)
    r = sub.add_parser("run", help="run a YAML study into <out>/<study>.parquet")
    r.add_argument("study", help="the study file (YAML)")
    r.add_argument("--out", default="results", help="output folder (default: results/)")
    r.add_argument("--jobs", type=int, default=None, help="threads or worker processes (default: cores)")
    r.add_argument(
        "--backend",
        choices=["threads", "loky", "dask"],
        default="threads",
        help="threads: this process (default); loky: worker processes; dask: a "
        "cluster (--scheduler) or local worker processes",
    )
    r.add_argument(
        "--scheduler", default=None, help="Dask scheduler address, tcp://HOST:PORT (with --backend dask)"
    )
    r.add_argument(
        "--fresh", action="store_true", help="discard an existing table of this study instead of resuming it"
    )
    r.add_argument("--quiet", action="store_true", help="no progress bar")
    r.add_argument(
        "--max-points", type=_count, default=None, metavar="N", help="refuse a larger grid (default 1e8)"
    )
    s = sub.add_parser("show", help="print a short summary of a result table")
    s.add_argument("table")
    pl = sub.add_parser("plot", help="draw a table's figure from its study's plot section")
    pl.add_argument("table")
    pl.add_argument(
        "--out",
        default=None,
        help="figure file (.png or .svg; default <table folder>/figures/<study>.png/.svg)",
    )
    rp = sub.add_parser("report", help="write REPORT.md: the paper's claims against the tables")
    rp.add_argument("results", nargs="?", default="results", help="folder of the paper's tables")
    o = sub.add_parser(
        "optimize",
        help="run a design study (an optimize: section): the best "
        "damper, its evaluations, summary and figures",
    )
    o.add_argument("study", help="the design study file (YAML)")
    o.add_argument("--out", default="results", help="output folder (default: results/)")
    o.add_argument("--jobs", type=int, default=1, help="worker processes (default: 1)")
    o.add_argument("--backend", choices=["loky", "dask"], default="loky")
    o.add_argument(
        "--scheduler", default=None, help="Dask scheduler address, tcp://HOST:PORT (with --backend dask)"
    )
    w = sub.add_parser("warmup", help="compile every kernel ahead of use (first run only, minutes)")
    w.add_argument("--jobs", type=int, default=2, help="compiling processes (default: 2)")
    return p


def _warmup(args):
    from tfd_fast.solvers.compiling import warmup

    if args.jobs < 1:
        return _fail(f"--jobs must be >= 1, got {args.jobs}")
    seconds = warmup(jobs=args.jobs)
    print(f"tfd: every kernel compiled ({seconds:.0f} s)", file=sys.stderr)
    return 0


def _optimize(args):
    from tfd_fast.report.design_report import run_design_study
    from tfd_fast.run.runner import RunError
    from tfd_fast.studies.design import load
    from tfd_fast.studies.study import StudyError

    if args.jobs < 1:
        return _fail(f"--jobs must be >= 1, got {args.jobs}")
    if args.scheduler and args.backend != "dask":
        return _fail("--scheduler needs --backend dask")
    try:
        study = load(args.study)
        runs = run_design_study(
            study, args.out, **_workers(args), log=lambda line: print(f"tfd: {line}", file=sys.stderr)
        )
    except (StudyError, RunError) as e:
        return _fail(str(e))
    print(f"tfd: {study.name}: {len(runs)} run(s) -> {args.out}/{study.name}.md", file=sys.stderr)
    return 0


def _count(text):
    """A positive whole number, also written 1e8."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number of points, got {text!r}") from None
    if not (value >= 1 and value == int(value)):
        raise argparse.ArgumentTypeError(f"expected a whole number >= 1, got {text!r}")
    return int(value)


def _workers(args):
    """Where a run computes: the --jobs, --backend and --scheduler options."""
    return dict(jobs=args.jobs, backend=args.backend, scheduler=args.scheduler)


def _fail(message, status=EXIT_BAD_INPUT):
    print(f"tfd: error: {message}", file=sys.stderr)
    return status


def _run(args):
    from tfd_fast.run.runner import DEFAULT_MAX_POINTS, EnvironmentFault, TableError, run
    from tfd_fast.studies.study import StudyError, load

    try:
        study = load(args.study)
    except StudyError as e:
        return _fail(str(e))
    if args.jobs is not None and args.jobs < 1:
        return _fail(f"--jobs must be >= 1, got {args.jobs}")
    if args.scheduler and args.backend != "dask":
        return _fail("--scheduler needs --backend dask")
    bar = None

    def progress(done, total):
        nonlocal bar
        if bar is None and not args.quiet:
            from tqdm import tqdm

            bar = tqdm(
                total=total, unit="pt", file=sys.stderr, desc=study.name, mininterval=0.5, dynamic_ncols=True
            )
        if bar is not None:
            bar.n = done
            bar.refresh()

    def log(line):
        (bar.write if bar is not None else print)(f"tfd: {line}", file=sys.stderr)

    try:
        summary = run(
            study,
            args.out,
            **_workers(args),
            fresh=args.fresh,
            progress=progress,
            log=log,
            max_points=args.max_points or DEFAULT_MAX_POINTS,
        )
    except (TableError, EnvironmentFault, OSError, KeyboardInterrupt) as e:
        if bar is not None:
            bar.close()
        return _run_failed(e)
    if bar is not None:
        bar.close()
    reused = f", {summary.chunks_reused} chunks reused" if summary.chunks_reused else ""
    repaired = f", {summary.chunks_repaired} damaged parts recomputed" if summary.chunks_repaired else ""
    print(
        f"tfd: {study.name}: {summary.points} points, {summary.not_converged} not converged, "
        f"{summary.seconds:.1f} s{reused}{repaired} -> {summary.table}",
        file=sys.stderr,
    )
    return 0


def _run_failed(e):
    """The one line and the exit status of a run that stopped."""
    from tfd_fast.run.runner import EnvironmentFault, TableBusy

    if isinstance(e, KeyboardInterrupt):
        print("tfd: interrupted; finished chunks are kept: run the same command to resume", file=sys.stderr)
        return EXIT_INTERRUPTED
    if isinstance(e, TableBusy):
        return _fail(str(e), EXIT_BUSY)
    if isinstance(e, EnvironmentFault):
        return _fail(str(e), EXIT_ENVIRONMENT)
    if isinstance(e, OSError):
        where = f" {e.filename}" if e.filename else ""
        return _fail(f"cannot use{where}: {e.strerror or e}; finished chunks are kept", EXIT_ENVIRONMENT)
    return _fail(str(e))


def _show(args):
    import pandas as pd

    from tfd_fast.run.table import table_metadata

    path = args.table
    if not os.path.exists(path):
        return _fail(f"{path}: no such table")
    try:
        df = pd.read_parquet(path)
        info = table_metadata(path)
    except (OSError, ValueError) as e:
        return _fail(f"{path}: not a readable Parquet table ({e})")
    print(f"table  {path}: {len(df)} rows")
    if info:
        v = info.get("versions", {})
        print(
            f"study  {info.get('study')} ({info.get('model')}), methods "
            f"{', '.join(info.get('methods', []))}, sweeps {', '.join(info.get('sweeps', []))}; "
            f"tfd-fast {v.get('tfd_fast')}, numba {v.get('numba')}, numpy {v.get('numpy')}"
        )
    if "status" in df:
        counts = ", ".join(f"{k} {n}" for k, n in df["status"].value_counts().items())
        print(f"status {counts}")
    for col in ("omega", "mu_n0", "mu_gamma", "md", "kd1", "amp", "amp_tuner"):
        if col in df and df[col].notna().any():
            vals = df[col].dropna()
            print(f"{col:<9} {vals.min():.6g} .. {vals.max():.6g} ({vals.nunique()} values)")
    where = [c for c in ("mu_n0", "mode") if c in df]  # a structure's table names them per contact
    modes = "method" in df and (df["method"] == "mode").any()  # a nonlinear-mode table
    if modes and df["damping_ratio"].notna().any():
        row = df.loc[df["damping_ratio"].idxmax()]
        print(
            f"most damping: damping_ratio {row['damping_ratio']:.6g} at amp {row['amp']:.6g}, "
            f"omega {row['omega']:.6g}" + "".join(f", {c} {row[c]:.6g}" for c in where)
        )
    elif "amp" in df and df["amp"].notna().any():
        row = df.loc[df["amp"].idxmax()]
        print(
            f"peak   amp {row['amp']:.6g} at omega {row['omega']:.6g}"
            + "".join(f", {c} {row[c]:.6g}" for c in where if c != "mode")
        )
    return 0


def _plot(args):
    from tfd_fast.report.plots import PlotError, plot_table

    if not os.path.exists(args.table):
        return _fail(f"{args.table}: no such table")
    try:
        paths = plot_table(args.table, args.out)
    except (PlotError, OSError, ValueError) as e:
        return _fail(f"{args.table}: {e}")
    print("tfd: wrote " + ", ".join(str(p) for p in paths), file=sys.stderr)
    return 0


def _report(args):
    from tfd_fast.report.claims import write_report

    try:
        path, rows = write_report(args.results)
    except FileNotFoundError as e:
        return _fail(str(e))
    print(f"tfd: {len(rows)} claims -> {path}", file=sys.stderr)
    return 0


def main(argv=None):
    args = _parser().parse_args(argv)
    return {
        "run": _run,
        "show": _show,
        "plot": _plot,
        "report": _report,
        "optimize": _optimize,
        "warmup": _warmup,
    }[args.command](args)


if __name__ == "__main__":
    sys.exit(main())
