"""The study runner: 2 jobs against 1 on a 10,000-point tunable grid for the threads backend
(the default) and for loky, in one run; the time per point that holds the GIL (what bounds the
threads' speed-up); and (on request: ``python -m benchmarks runner_big``) the wall time and peak
memory of a 1,000,000-point grid against a 100,000-point one, memory summed over the `tfd run`
process and its workers."""

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from numba import njit

from tfd_fast.run import runner
from tfd_fast.solvers import ti as steady
from tfd_fast.studies import study as st

from .common import stats, write

# issue 14: two jobs at least this many times faster than one
TARGET_SPEEDUP = 1.9
# (backend, jobs) timed, interleaved round by round so that the load of a shared machine falls
# on all of them alike
CONFIGS = (("threads", 1), ("threads", 2), ("loky", 1), ("loky", 2))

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


# one fixed piece of kernel work (a tunable up-sweep, repeated), timed in a fresh interpreter
PAIR_WORK = r"""
import time, numpy as np, tfd_fast as tfd
model = tfd.Tunable(m=1.0, c=0.1, k=0.9, f0=1.0, kd=0.05, kd1=0.05, md=0.111, mu_n0=2.0,
                    mu_gamma=0.01)
omegas = np.linspace(0.6, 1.4, 200)
tfd.sweep(model, omegas)
t0 = time.perf_counter()
for _ in range(40):
    tfd.sweep(model, omegas)
print(time.perf_counter() - t0)
"""


def platform_pair(repeats):
    """The machine's own ceiling for two jobs: the same kernel work in one process alone, and
    in two independent processes at once (no shared Python, no GIL), interleaved round by
    round. Two jobs can at best be 2 t_alone / t_pair times faster than one."""
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1])}

    def start():
        return subprocess.Popen([sys.executable, "-c", PAIR_WORK], env=env, text=True, stdout=subprocess.PIPE)

    alone, pair = [], []
    for _ in range(repeats):
        alone.append(float(start().communicate()[0]))
        procs = [start(), start()]
        pair.append(max(float(p.communicate()[0]) for p in procs))
    return {
        "alone": stats(alone),
        "pair": stats(pair),
        "ceiling": 2 * stats(alone)["median"] / stats(pair)["median"],
    }


def scaling(repeats):
    """Median wall time of the same 10,000-point run for each of CONFIGS (warm JIT cache; one
    untimed run of each first, which also starts loky's worker processes that later runs
    reuse)."""
    out = {}
    with tempfile.TemporaryDirectory() as d:
        s = st.load(_study(d, 25, 100))
        assert s.n_points == 10_000
        ts = {c: [] for c in CONFIGS}
        cpu = {c: [] for c in CONFIGS if c[0] == "threads"}
        load = [os.getloadavg()[0]]
        for r in range(-1, repeats):
            for backend, jobs in CONFIGS:
                c0 = time.process_time()
                summary = runner.run(s, Path(d) / f"{backend}{jobs}-{r}", jobs=jobs, backend=backend)
                if r >= 0:
                    ts[backend, jobs].append(summary.seconds)
                    if backend == "threads":  # this process does all of the work
                        cpu[backend, jobs].append(time.process_time() - c0)
        load.append(os.getloadavg()[0])
        for backend, jobs in CONFIGS:
            out[f"{backend}_jobs_{jobs}"] = stats(ts[backend, jobs])
        for backend, jobs in cpu:
            out[f"{backend}_jobs_{jobs}_cpu"] = stats(cpu[backend, jobs])
        # 1-minute load average of the machine before and after (the other work on it)
        out["load_average"] = load
        out["gil"] = gil_held(s)
    out["platform"] = platform_pair(max(repeats, 2))
    out["points"] = 10_000
    for backend in ("threads", "loky"):
        out[f"{backend}_speedup"] = out[f"{backend}_jobs_1"]["median"] / out[f"{backend}_jobs_2"]["median"]
    return out


@njit(nogil=True)
def _no_sweep(
    ks,
    resp,
    omegas,
    rate,
    n_min,
    tol,
    max_periods,
    warmup,
    z0,
    modes0,
    warmup0,
    from_rest0,
    out0,
    efric0,
    omega0,
    rigid,
    slots,
    first,
    stop,
    out,
    z_out,
    modes_out,
    acc_out,
    dof_out,
):
    """_kernels.sweep.sweep_rows that computes nothing (every point 'ok', all zeros)."""
    for i in range(first, stop):
        out[i, 10] = 0.0


def gil_held(s, lines=20, repeats=7):
    """Thread CPU time per point of compute_chunk over the first ``lines`` lines of ``s``
    (best of ``repeats``): with the kernels ("cpu_us"), and with the sweep kernel swapped for
    one that computes nothing ("gil_us": all that holds the GIL, the Python driver and the
    Arrow table), as for a thread of the threads backend."""
    chunk = runner.Chunk(0, 0, lines)
    n = lines * len(s.omega)

    def best(k):
        runner.compute_chunk(s, chunk)
        t = []
        for _ in range(k):
            t0 = time.thread_time()
            runner.compute_chunk(s, chunk)
            t.append(time.thread_time() - t0)
        return min(t) / n * 1e6

    cpu = best(3)
    real, steady._sweep.sweep_rows = steady._sweep.sweep_rows, _no_sweep
    try:
        gil = best(repeats)
    finally:
        steady._sweep.sweep_rows = real
    return {"cpu_us": cpu, "gil_us": gil, "points": n}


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
        proc = subprocess.Popen(
            [
                sys.executable,
                "-m",
                "tfd_fast.cli",
                "run",
                str(path),
                "--out",
                str(Path(d) / "out"),
                "--jobs",
                str(jobs),
                "--quiet",
            ],
            stderr=subprocess.PIPE,
            text=True,
        )
        peak = 0
        while proc.poll() is None:
            peak = max(peak, _tree_rss(proc.pid))
            time.sleep(0.2)
        seconds = time.perf_counter() - t0
        err = proc.stderr.read()
        if proc.returncode != 0:
            raise RuntimeError(err)
        size = sum(f.stat().st_size for f in (Path(d) / "out").rglob("*.parquet"))
    return {
        "points": n_mu * 4 * n_omega,
        "jobs": jobs,
        "seconds": seconds,
        "peak_rss_bytes": peak,
        "table_bytes": size,
        "summary": err.strip().splitlines()[-1],
    }


def run(quick=False):
    result = {"targets": {"speedup_2_jobs": TARGET_SPEEDUP}, "scaling": scaling(1 if quick else 5)}
    return write("runner", result), result


def run_big(quick=False):
    # DESIGN section 5: a 1e6-point grid in <= 30 s on 2 cores, memory flat in the grid size
    result = {
        "targets": {"peak_rss_bytes": 1e9, "seconds_1e6": 30},
        "grid_1e5": big_run(250, 100),
        "grid_1e6": big_run(2500, 100),
    }
    return write("runner_big", result), result


def summary(result):
    sc = result["scaling"]
    target = result["targets"]["speedup_2_jobs"]
    if "threads_speedup" not in sc:  # recorded before the threads backend
        return _summary_loky_only(sc, target)
    rows = [
        "| runner, 10,000-point tunable grid (median wall) | --jobs 1 | --jobs 2 | speed-up "
        f"| target {target}x |",
        "|---|---|---|---|---|",
    ]
    for backend, label in (("threads", "threads (the default)"), ("loky", "loky processes")):
        one, two = sc[f"{backend}_jobs_1"], sc[f"{backend}_jobs_2"]
        speedup = sc[f"{backend}_speedup"]
        rows.append(
            f"| {label} | {one['median']:.2f} s | {two['median']:.2f} s | "
            f"{speedup:.2f}x | {'met' if speedup >= target else 'not met'} |"
        )
    if "threads_jobs_2_cpu" in sc:
        cpu1, cpu2 = sc["threads_jobs_1_cpu"]["median"], sc["threads_jobs_2_cpu"]["median"]
        rows.append(
            f"\nCPU time of the threaded runs (median): {cpu1:.2f} s with 1 job, "
            f"{cpu2:.2f} s with 2, in {sc['threads_jobs_2']['median']:.2f} s of wall "
            f"time: {cpu2 / sc['threads_jobs_2']['median']:.2f} cores busy of 2; the same "
            f"points cost {abs(100 * (cpu2 / cpu1 - 1)):.0f}% "
            f"{'more' if cpu2 >= cpu1 else 'less'} CPU time on two cores than on one "
            f"(which alone bounds the speed-up at {2 * cpu1 / cpu2:.2f}x). Load "
            f"average of the machine (1 min) before and after: "
            f"{sc['load_average'][0]:.1f}, {sc['load_average'][1]:.1f} (2 cores)."
        )
    if "platform" in sc:
        pf = sc["platform"]
        rows.append(
            f"\nThe machine's own ceiling: the same kernel work (a tunable sweep) took "
            f"{pf['alone']['median']:.2f} s in one process alone and "
            f"{pf['pair']['median']:.2f} s in each of two independent processes at once "
            f"(medians of {pf['alone']['repeats']}, interleaved), so two jobs can be at "
            f"most {pf['ceiling']:.2f}x faster than one here, whatever the runner does."
        )
    g = sc["gil"]
    rows.append(
        f"\nPer point of the time-integration lines (thread CPU time, {g['points']} "
        f"points): {g['cpu_us']:.0f} us in all, of which {g['gil_us']:.1f} us hold the "
        f"GIL (the Python driver and the Arrow table, measured with the sweep kernel "
        f"swapped for one that computes nothing): {100 * g['gil_us'] / g['cpu_us']:.1f}% "
        "of the time, what bounds the threads' speed-up. The machine is shared with "
        "other work: runs are interleaved round by round, medians of "
        f"{one['repeats']}."
    )
    return "\n".join(rows)


def _summary_loky_only(sc, target):
    ok = "met" if sc["speedup"] >= target else "not met"
    return "\n".join(
        [
            "| runner | measured | target | |",
            "|---|---|---|---|",
            f"| 10,000-point tunable grid, --jobs 1 (median wall) | {sc['jobs_1']['median']:.2f} s | | |",
            f"| same, --jobs 2 | {sc['jobs_2']['median']:.2f} s (first run, starting the "
            f"workers: {sc['jobs_2']['max']:.2f} s) | | |",
            f"| speed-up, 2 jobs over 1 | {sc['speedup']:.2f}x | {target}x | {ok} |",
        ]
    )


def summary_big(result):
    rows = [
        "| big grids (`tfd run --jobs 2`) | wall time | peak memory (all processes) | table on disk |",
        "|---|---|---|---|",
    ]
    for key in ("grid_1e5", "grid_1e6"):
        g = result[key]
        rows.append(
            f"| {g['points']:,} points | {g['seconds']:.0f} s | "
            f"{g['peak_rss_bytes'] / 2**20:.0f} MiB | {g['table_bytes'] / 2**20:.0f} MiB |"
        )
    g = result["grid_1e6"]
    limit = result["targets"]["seconds_1e6"]
    rows.append(
        f"\nTargets (DESIGN 5): 1e6 points in <= {limit:.0f} s "
        f"({'met' if g['seconds'] <= limit else 'not met'}: "
        f"{g['seconds'] / g['points'] * 2e6:.0f} us of CPU a point on 2 cores), "
        f"memory flat and under 1 GB ({'met' if g['peak_rss_bytes'] < 1e9 else 'not met'})."
    )
    return "\n".join(rows)


class _Big:
    run = staticmethod(run_big)
    summary = staticmethod(summary_big)


big = _Big()
