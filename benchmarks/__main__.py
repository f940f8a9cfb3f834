"""Run the benchmark suite, one benchmark at a time: ``python -m benchmarks [--quick]``.

Writes benchmarks/results/<name>.json and benchmarks/results/SUMMARY.md.
"""
import argparse
import sys
import time

from . import engine
from .common import RESULTS, machine

SUITE = {"engine": engine}


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m benchmarks")
    parser.add_argument("--quick", action="store_true", help="few repeats: checks the suite runs")
    parser.add_argument("names", nargs="*", choices=[[]] + list(SUITE), default=[],
                        help="benchmarks to run (default: all)")
    args = parser.parse_args(argv)
    names = args.names or list(SUITE)
    sections = []
    for name in names:
        t0 = time.perf_counter()
        print(f"[bench] {name} ...", file=sys.stderr, flush=True)
        path, result = SUITE[name].run(quick=args.quick)
        print(f"[bench] {name}: {time.perf_counter() - t0:.1f} s -> {path}", file=sys.stderr)
        sections.append(f"## {name}\n\n{SUITE[name].summary(result)}\n")
    m = machine()
    head = (f"# Benchmark summary\n\nMachine: {m['cpu']}, {m['cores']} cores; Python {m['python']}, "
            f"numpy {m['numpy']}, numba {m['numba']}; tfd-fast {m['tfd_fast']} at {m['commit']}; "
            f"{m['date']}.\nCommand: `python -m benchmarks{' --quick' if args.quick else ''}"
            f"{' ' + ' '.join(args.names) if args.names else ''}`"
            f"{' (quick mode: timings are indicative only)' if args.quick else ''}.\n\n")
    if not args.quick:
        RESULTS.mkdir(exist_ok=True)
        (RESULTS / "SUMMARY.md").write_text(head + "\n".join(sections))
    print(head + "\n".join(sections))
    return 0


if __name__ == "__main__":
    sys.exit(main())
