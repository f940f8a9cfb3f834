"""This engine against the first one (commit d461800, DESIGN section 5) and against the paper
models' own kernels before the general path (75f1ceb, issue 10), side by side in one run.

Each baseline's tree is extracted from git (``git archive``, no network) into a temporary
folder, and the same timing script runs under each tree in a fresh interpreter of this Python,
one after the other (never at the same time: the machine has 2 cores), in ROUNDS interleaved
rounds whose medians are reported (the shared machine's load changes by 2x within minutes). Measured per
model (the Fig. 4 one-DOF grid, the Fig. 11 tunable grid): median seconds per point from rest,
per point along up-sweeps, periods per point, and how far the amplitudes of the two engines
are apart where both converged (the same branches: from rest, and up-sweeps).
"""

import json
import subprocess
import sys
import tarfile
import tempfile
from io import BytesIO
from pathlib import Path

import numpy as np

from .common import write

FIRST_ENGINE = "d461800"
# the last engine with the paper models' own kernels, before the general n-DOF, k-contact path
# (issue 10: the paper models through the general path no slower than through their own)
OWN_KERNELS = "75f1ceb"
ROOT = Path(__file__).resolve().parents[1]

# the script each engine runs: prints one JSON line (it must work on both APIs)
SCRIPT = r"""
import json, sys, time
import numpy as np
import tfd_fast as tfd
FIG4 = dict(m=1.0, c=0.01, k=0.9, f0=1.0, kd=0.1, mu_gamma=0.1)
FIG11 = dict(m=1.0, c=0.1, k=0.9, f0=1.0, kd=0.05, kd1=0.05, md=0.111, mu_gamma=0.01)
GRIDS = {
    "one_dof": (lambda mu: tfd.OneDof(**FIG4, mu_n0=mu), (-0.2, 0.1, 0.5, 1.0, 2.0, 5.0),
                np.round(np.arange(0.92, 1.0401, 0.01), 2)),
    "tunable": (lambda mu: tfd.Tunable(**FIG11, mu_n0=mu), (-0.2, 1.0, 2.0, 5.0, 10.0),
                np.round(np.arange(0.6, 1.4001, 0.02), 2)),
}
repeats = int(sys.argv[1])

def median_time(f):
    f()
    ts = []
    for _ in range(repeats):
        t0 = time.perf_counter(); f(); ts.append(time.perf_counter() - t0)
    return float(np.median(ts))

out = {}
for name, (model_of, mus, omegas) in GRIDS.items():
    rest_t, rest_p, rest_amp, rest_ok = [], [], [], []
    sweep_t, sweep_p, sweep_amp, sweep_ok = [], [], [], []
    for mu in mus:
        model = model_of(mu)
        for w in omegas:
            rest_t.append(median_time(lambda: tfd.steady_state(model, float(w))))
            r = tfd.steady_state(model, float(w))
            rest_p.append(r.periods); rest_amp.append(r.amp); rest_ok.append(r.status == "ok")
        up = lambda: tfd.sweep(model, omegas, direction="up")
        sweep_t.append(median_time(up) / len(omegas))
        for r in up():
            sweep_p.append(r.periods); sweep_amp.append(r.amp); sweep_ok.append(r.status == "ok")
    out[name] = {"rest_seconds": float(np.median(rest_t)), "rest_periods": rest_p,
                 "rest_amp": rest_amp, "rest_ok": rest_ok,
                 "sweep_seconds": float(np.median(sweep_t)), "sweep_periods": sweep_p,
                 "sweep_amp": sweep_amp, "sweep_ok": sweep_ok}
print(json.dumps(out))
"""


def extract(commit, into):
    data = subprocess.run(["git", "-C", str(ROOT), "archive", commit], check=True, capture_output=True).stdout
    with tarfile.open(fileobj=BytesIO(data)) as tar:
        tar.extractall(into, filter="data")
    return Path(into)


def measure(tree, repeats):
    env = {"PYTHONPATH": str(tree), "PATH": "/usr/bin:/bin"}
    done = subprocess.run(
        [sys.executable, "-c", SCRIPT, str(repeats)],
        check=True,
        env=env,
        capture_output=True,
        text=True,
        cwd=tree,
    )
    return json.loads(done.stdout.strip().splitlines()[-1])


def compare(first, now):
    rows = {}
    for name in now:
        a, b = first[name], now[name]
        diffs = {}
        for kind in ("rest", "sweep"):
            ok = np.array(a[kind + "_ok"]) & np.array(b[kind + "_ok"])
            x, y = np.array(a[kind + "_amp"])[ok], np.array(b[kind + "_amp"])[ok]
            diffs[kind] = {
                "points_both_ok": int(ok.sum()),
                "points": len(ok),
                "max_amp_rel_diff": float(np.max(np.abs(x - y) / np.abs(x))),
            }
        rows[name] = {
            "first": {
                "rest_seconds": a["rest_seconds"],
                "sweep_seconds": a["sweep_seconds"],
                "rest_periods_median": float(np.median(a["rest_periods"])),
                "sweep_periods_median": float(np.median(a["sweep_periods"])),
            },
            "now": {
                "rest_seconds": b["rest_seconds"],
                "sweep_seconds": b["sweep_seconds"],
                "rest_periods_median": float(np.median(b["rest_periods"])),
                "sweep_periods_median": float(np.median(b["sweep_periods"])),
            },
            "speedup_rest": a["rest_seconds"] / b["rest_seconds"],
            "speedup_sweep": a["sweep_seconds"] / b["sweep_seconds"],
            # the same ratios round by round (each round times both engines minutes apart)
            "speedup_rest_rounds": [
                x / y for x, y in zip(a.get("rest_seconds_rounds", []), b.get("rest_seconds_rounds", []))
            ],
            "speedup_sweep_rounds": [
                x / y for x, y in zip(a.get("sweep_seconds_rounds", []), b.get("sweep_seconds_rounds", []))
            ],
            "amp": diffs,
        }
    return rows


# the trees are timed in this many rounds, interleaved (first, own kernels, now, first, ...),
# so that a change of the shared machine's load falls on all three alike; each figure is the
# median over the rounds (5 short rounds rather than 3 longer ones: the host's speed changes by
# 2x within a minute, and a round's ratio is only as good as its engines' neighbouring runs)
ROUNDS = 5
REPEATS = 3


def merge(rounds):
    """One engine's measurements over the rounds: the median seconds, the rest from the first
    round (periods and amplitudes are the same in every round)."""
    out = {}
    for name, first in rounds[0].items():
        out[name] = dict(first)
        for key in ("rest_seconds", "sweep_seconds"):
            values = [r[name][key] for r in rounds]
            out[name][key] = float(np.median(values))
            out[name][key + "_rounds"] = values
    return out


def run(quick=False):
    repeats, rounds = (3, 1) if quick else (REPEATS, ROUNDS)
    with tempfile.TemporaryDirectory() as a, tempfile.TemporaryDirectory() as b:
        trees = {"first": extract(FIRST_ENGINE, a), "own": extract(OWN_KERNELS, b), "now": ROOT}
        runs = {name: [] for name in trees}
        for _ in range(rounds):
            for name, tree in trees.items():
                runs[name].append(measure(tree, repeats))
    first, own, now = (merge(runs[name]) for name in ("first", "own", "now"))
    result = {
        "first_engine": FIRST_ENGINE,
        "repeats": repeats,
        "rounds": rounds,
        "models": compare(first, now),
        "own_kernels": OWN_KERNELS,
        "against_own_kernels": compare(own, now),
        "breakdown": breakdown(),
    }
    return write("first_engine", result), result


TARGETS = {"one_dof": (50e-6, 20e-6), "tunable": (100e-6, 40e-6)}


def summary(result):
    lines = [
        "| model | first engine (d461800): per point from rest / along a sweep | now | "
        "speed-up | target (DESIGN 5) | amp: max rel. diff where both ok |",
        "|---|---|---|---|---|---|",
    ]
    for name, r in result["models"].items():
        f, n = r["first"], r["now"]
        t_rest, t_sweep = TARGETS[name]
        met = (
            "met"
            if n["rest_seconds"] <= t_rest
            and n["sweep_seconds"] <= t_sweep
            and min(r["speedup_rest"], r["speedup_sweep"]) >= 4
            else "not met"
        )
        amp = r["amp"]
        lines.append(
            f"| {name} | {f['rest_seconds'] * 1e6:.0f} us ({f['rest_periods_median']:.0f} periods)"
            f" / {f['sweep_seconds'] * 1e6:.0f} us ({f['sweep_periods_median']:.0f}) "
            f"| {n['rest_seconds'] * 1e6:.0f} us ({n['rest_periods_median']:.0f}) / "
            f"{n['sweep_seconds'] * 1e6:.0f} us ({n['sweep_periods_median']:.0f}) "
            f"| {r['speedup_rest']:.2f}x / {r['speedup_sweep']:.2f}x "
            f"| {t_rest * 1e6:.0f} / {t_sweep * 1e6:.0f} us, >= 4x: {met} "
            f"| from rest {amp['rest']['max_amp_rel_diff']:.1e} ({amp['rest']['points_both_ok']}/"
            f"{amp['rest']['points']}), sweeps {amp['sweep']['max_amp_rel_diff']:.1e} "
            f"({amp['sweep']['points_both_ok']}/{amp['sweep']['points']}) |"
        )
    if "against_own_kernels" in result:
        lines += [
            "",
            f"Against the paper models' own kernels ({result['own_kernels']}, before the "
            "general n-DOF, k-contact path), same run; target: no slower (DESIGN 5):",
            "",
            "| model | own kernels: from rest / along a sweep | general path now | ratio | "
            "no slower | amp: max rel. diff where both ok |",
            "|---|---|---|---|---|---|",
        ]
        for name, r in result["against_own_kernels"].items():
            f, n, amp = r["first"], r["now"], r["amp"]
            slower = min(r["speedup_rest"], r["speedup_sweep"]) < 1.0
            lines.append(
                f"| {name} | {f['rest_seconds'] * 1e6:.0f} us ({f['rest_periods_median']:.0f} "
                f"periods) / {f['sweep_seconds'] * 1e6:.0f} us ({f['sweep_periods_median']:.0f}) "
                f"| {n['rest_seconds'] * 1e6:.0f} us / {n['sweep_seconds'] * 1e6:.0f} us "
                f"| {r['speedup_rest']:.2f}x / {r['speedup_sweep']:.2f}x "
                f"| {'not met' if slower else 'met'} "
                f"| from rest {amp['rest']['max_amp_rel_diff']:.1e}, sweeps "
                f"{amp['sweep']['max_amp_rel_diff']:.1e} |"
            )
    if result.get("rounds", 1) > 1:
        rounds = "; ".join(
            f"{name} from rest "
            + ", ".join(f"{x:.2f}x" for x in r["speedup_rest_rounds"])
            + ", along a sweep "
            + ", ".join(f"{x:.2f}x" for x in r["speedup_sweep_rounds"])
            for name, r in result["models"].items()
        )
        lines += [
            "",
            f"Medians of {result['rounds']} interleaved rounds (each engine timed in "
            f"every round). Speed-up over the first engine round by round: {rounds}.",
        ]
    b = result["breakdown"]
    per = b["period_slipping_s"]
    steps = b["steps_per_period"]
    quiet = steps * b["quiet_step_s"]
    lines += [
        "",
        "Where a one-DOF point's time goes (Fig. 4, omega 0.98, mu_n0 1; this engine):",
        "",
        "| part | measured |",
        "|---|---|",
        f"| set-up of one point (step-matrix table, phase tables, work arrays) | {b['solver_setup_s'] * 1e6:.1f} us |",
        f"| one step matrix (a contact-state combination first met; 3 per point here) | {b['step_matrix_miss_s'] * 1e6:.1f} us |",
        f"| one quiet step (no transition near) | {b['quiet_step_s'] * 1e9:.0f} ns, {b['quiet_step_with_jacobian_s'] * 1e9:.0f} ns with the Jacobian |",
        f"| one period, {steps} steps (the default), contact open (no transition) | {b['period_open_s'] * 1e6:.1f} us |",
        f"| one period, {steps} steps, {b['transitions_per_period']} transitions, integrals taken (a point's final period) | {per * 1e6:.1f} us, {b['period_slipping_with_jacobian_s'] * 1e6:.1f} us with the Jacobian |",
        f"| of which the split steps (period less {steps} quiet steps) | {(per - quiet) * 1e6:.1f} us, {(per - quiet) / b['transitions_per_period'] * 1e6:.1f} us each |",
    ]
    if "period_slipping_iteration_s" in b:
        lines.append(
            f"| one Newton iteration's period (the Jacobian, no integrals) | {b['period_slipping_iteration_s'] * 1e6:.1f} us |"
        )
    return "\n".join(lines)


BREAKDOWN = r'''
import json, math, time
import numpy as np
from numba import njit
import tfd_fast as tfd
from tfd_fast.solvers.packing import packed
from tfd_fast._kernels import shooting as sh, stepper as st
from tfd_fast.schema import DEFAULT_SOLVER

N = DEFAULT_SOLVER["steps_per_period"]
FIG4 = dict(m=1.0, c=0.01, k=0.9, f0=1.0, kd=0.1, mu_gamma=0.1)

@njit
def setup(ks, n_steps, slots, reps):
    for _ in range(reps):
        sh.Solver_for(ks, n_steps, 0, slots, 0, 12)

# the parts as the kernels run them: without numba's runtime (no reference counts, _nrt=False)
@njit(_nrt=False)
def parts(ks, z, modes, zz, mm, sv, omega, n_steps, reps, which, exact, tg):
    h = 2 * math.pi / omega / n_steps
    sv.ws[st.EXACT_INTEGRALS][0] = exact
    for _ in range(reps):
        if which == 1:
            st.clear_cache(sv.cache)     # forget the table: every lookup a miss
            st.lookup(modes, sv.cache, ks, omega, h)
        else:
            for c in range(z.shape[0]):
                zz[c] = z[c]
            for c in range(modes.shape[0]):
                mm[c] = modes[c]
            st.period(zz, mm, ks, 0, omega, n_steps, sv.cache, sv.tabs, sv.ws, sv.acc,
                      sv.no_rec, tg)

def per_call(which, model, z, modes, omega, n_steps, J, exact=1.0, reps=3000):
    """Median seconds of one call of part ``which`` (0 set-up, 1 step-matrix miss, 2 period;
    exact: the period's integrals taken (the final period) or not (Newton's iterations))."""
    pk = packed(model).ti
    sv = sh.Solver_for(pk.ks, n_steps, 0, pk.slots, 0, 12)
    tg = sv.no_tg if J.shape[0] == 0 else sv.tg
    if which == 0:
        run = lambda n: setup(pk.ks, n_steps, pk.slots, n)
    else:
        zz, mm = z.copy(), modes.copy()
        run = lambda n: parts(pk.ks, z, modes, zz, mm, sv, omega, n_steps, n, which, exact, tg)
    run(1)
    ts = []
    for _ in range(5):
        t0 = time.perf_counter()
        run(reps)
        ts.append((time.perf_counter() - t0) / reps)
    return float(np.median(ts))

none, J3 = np.zeros((0, 0)), np.zeros((3, 3))
slipping = tfd.OneDof(**FIG4, mu_n0=1.0)
r = tfd.steady_state(slipping, 0.98)
PHASE_0 = [1.0, 1.0, 0.0]   # the augmented state's ONE, COS, SIN at phase 0
z = np.concatenate([r.state, PHASE_0])
stick = np.array([0])
open_ = tfd.OneDof(**FIG4, mu_n0=-0.2)
zo = np.concatenate([tfd.steady_state(open_, 0.98).state, PHASE_0])


@njit
def transitions(ks, z, modes, slots, omega, n_steps):
    sv = sh.Solver_for(ks, n_steps, 0, slots, 0, 12)
    st.period(z.copy(), modes.copy(), ks, 0, omega, n_steps, sv.cache, sv.tabs, sv.ws, sv.acc,
              sv.no_rec, sv.no_tg)
    return int(sv.acc[st.A_NTRANS])


out = {
    "steps_per_period": N,
    "solver_setup_s": per_call(0, slipping, z, stick, 0.98, N, none),
    "step_matrix_miss_s": per_call(1, slipping, z, stick, 0.98, N, none),
    "quiet_step_s": (per_call(2, open_, zo, np.array([3]), 0.98, 4096, none) -
                     per_call(2, open_, zo, np.array([3]), 0.98, 1024, none)) / 3072,
    "quiet_step_with_jacobian_s": (per_call(2, open_, zo, np.array([3]), 0.98, 4096, J3) -
                                   per_call(2, open_, zo, np.array([3]), 0.98, 1024, J3)) / 3072,
    "period_slipping_s": per_call(2, slipping, z, stick, 0.98, N, none),
    "period_slipping_with_jacobian_s": per_call(2, slipping, z, stick, 0.98, N, J3),
    "period_slipping_iteration_s": per_call(2, slipping, z, stick, 0.98, N, J3, exact=0.0),
    "period_open_s": per_call(2, open_, zo, np.array([3]), 0.98, N, none),
    "transitions_per_period": transitions(packed(slipping).ti.ks, z, stick, packed(slipping).ti.slots,
                                          0.98, N),
}
print(json.dumps(out))
'''


def breakdown():
    """Where a one-DOF point's time goes (this engine, Fig. 4 at omega 0.98, mu_n0 1)."""
    done = subprocess.run(
        [sys.executable, "-c", BREAKDOWN],
        check=True,
        capture_output=True,
        text=True,
        cwd=ROOT,
        env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"},
    )
    return json.loads(done.stdout.strip().splitlines()[-1])
