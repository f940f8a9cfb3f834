"""Run the benchmark suite, one benchmark at a time: ``python -m benchmarks [--quick]``.

Writes benchmarks/results/<name>.json and benchmarks/results/SUMMARY.md.
"""

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

from . import (
    accuracy,
    common,
    compile_time,
    design,
    engine,
    first_engine,
    hbm,
    hbm_structures,
    laws,
    modes,
    paper,
    runner,
    scale,
    stiff,
    structures,
)
from .common import machine

SUITE = {
    "engine": engine,
    "hbm": hbm,
    "runner": runner,
    "paper": paper,
    "accuracy": accuracy,
    "compile": compile_time,
    "modes": modes,
}
ON_REQUEST = {
    "runner_big": runner.big,
    "structures": structures,
    "hbm_structures": hbm_structures,
    "design": design,
    "first_engine": first_engine,
    "accuracy_energies": accuracy.energies,
    "scale": scale,
    "laws": laws,
    "stiff": stiff,
}


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m benchmarks")
    parser.add_argument("--quick", action="store_true", help="few repeats: checks the suite runs")
    parser.add_argument(
        "--results",
        default=None,
        help="folder for the JSON and SUMMARY.md (default: benchmarks/results; "
        "with --quick a temporary folder, so recorded figures stay)",
    )
    parser.add_argument(
        "names",
        nargs="*",
        default=[],
        help=f"benchmarks to run (default: {', '.join(SUITE)}; on request: {', '.join(ON_REQUEST)})",
    )
    args = parser.parse_args(argv)
    if args.results:
        common.RESULTS = Path(args.results)
    elif args.quick:
        common.RESULTS = Path(tempfile.mkdtemp(prefix="tfd-bench-quick-"))
    RESULTS = common.RESULTS
    known = {**SUITE, **ON_REQUEST}
    names = args.names or list(SUITE)
    for name in names:
        if name not in known:
            parser.error(f"unknown benchmark {name!r}; known: {', '.join(known)}")
    for name in names:
        t0 = time.perf_counter()
        print(f"[bench] {name} ...", file=sys.stderr, flush=True)
        path, result = known[name].run(quick=args.quick)
        print(f"[bench] {name}: {time.perf_counter() - t0:.1f} s -> {path}", file=sys.stderr)
    sections = []
    for name in known:
        path = RESULTS / f"{name}.json"
        if path.exists():
            result = json.loads(path.read_text())
            sections.append(
                f"## {name}\n\n{known[name].summary(result)}\n\n"
                f"Recorded {result['machine']['date']} at {result['machine']['commit']} "
                f"by `{result.get('command', 'python -m benchmarks')}`.\n"
            )
    m = machine()
    head = (
        f"# Benchmark summary\n\nMachine: {m['cpu']}, {m['cores']} cores; Python {m['python']}, "
        f"numpy {m['numpy']}, numba {m['numba']}; tfd-fast {m['tfd_fast']} at {m['commit']}; "
        f"{m['date']}.\nCommand: `python -m benchmarks{' --quick' if args.quick else ''}"
        f"{' ' + ' '.join(args.names) if args.names else ''}`"
        f"{' (quick mode: timings are indicative only)' if args.quick else ''}.\n\n"
    )
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / "SUMMARY.md").write_text(head + "\n".join(sections))
    print(f"[bench] summary -> {RESULTS / 'SUMMARY.md'}", file=sys.stderr)
    print(head + "\n".join(sections))
    return 0


if __name__ == "__main__":
    sys.exit(main())
