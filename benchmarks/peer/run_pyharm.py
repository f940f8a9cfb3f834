"""Peer benchmark: pyHarm (PyPI ``pyHarm-os``) on the one-DOF friction damper.

Run with the peer venv's python, never the project's: ``python run_pyharm.py OUT.json``
(benchmarks/peer_pyharm.py builds that venv and calls this script).

System (theta = omega t): m x'' + c x' + k x + fn = f0 cos(omega t), m = 1, c = 0.01, k = 0.9,
f0 = 1, and a Jenkins element to ground: spring kd = 0.1 in series with a Coulomb slider of
constant limit mu_n0 (the paper's Fig. 4 system with mu_gamma = 0).

In pyHarm this is one substructure (1 node, 1 dof: M, C, K), a ``CosinusForcing`` of amplitude
f0 and a ``Jenkins`` connector (k = kd, mu = mu_n0, N0 = 1) to ground. Every point is an
independent single-frequency solve: an ``frf`` analysis with the ``nocontinuation`` corrector
at puls_start = omega, the ``NewtonRaphson`` solver (pyHarm defaults: tol 1e-8 on the residual
norm and on the step, at most 300 iterations) and the ``solnumber`` stopper with
max_solutions = 1, so ``Maestro.operate`` returns after the first (fixed-frequency) solution.
The start is pyHarm's own (the linear solution of the Jacobian at zero, i.e. the joint stuck);
when Newton fails from it, a second solve starts from the linear solution with the joint open
(k only), as tfd-fast also tries both. The time of a point is the whole of it: building the
``Maestro`` from the input dictionary plus ``operate()``, both attempts when there are two.
"""

import json
import logging
import math
import os
import platform
import shutil
import sys
import tempfile
import time
import traceback
import warnings

M, C, K, F0, KD = 1.0, 0.01, 0.9, 1.0, 0.1
OMEGAS = (0.94, 0.98, 1.02)
MU_N0 = (0.5, 1.0, 2.0)
CONFIGS = ((1, 256), (1, 1024), (7, 256), (7, 1024))  # (harmonics, time samples)
REPEATS = 3


def _isolate_pyharm_files():
    """pyHarm writes $HOME/.pyHarm/settings.json and ./.pyHarm/context.json when imported;
    point both into a scratch folder so that running this script leaves nothing behind."""
    scratch = tempfile.mkdtemp(prefix="pyharm-home-")
    os.environ["HOME"] = scratch
    os.environ.setdefault("PYHARM_CONTEXT_FILE", os.path.join(scratch, "context.json"))
    return scratch


def _input(np, omega, mu_n0, harmonics, samples):
    return {
        "system": {"type": "Base", "nh": int(harmonics), "nti": int(samples)},
        "substructures": {
            "blade": {
                "type": "substructure",
                "ndofs": 1,
                "matrix": {"M": np.array([[M]]), "C": np.array([[C]]), "K": np.array([[K]])},
            }
        },
        "connectors": {
            "forcing": {"type": "CosinusForcing", "connect": {"blade": [0]}, "dirs": [0], "amp": F0},
            "joint": {
                "type": "Jenkins",
                "connect": {"blade": [0]},
                "dirs": [0],
                "k": KD,
                "mu": float(mu_n0),
                "N0": 1.0,
            },
        },
        "analysis": {
            "point": {
                "study": "frf",
                "solver": "NewtonRaphson",
                "corrector": "nocontinuation",
                "stopper": "solnumber",
                "stopper_options": {"max_solutions": 1},
                "puls_inf": float(omega),
                "puls_sup": float(omega),
                "puls_start": float(omega),
                "verbose": False,
            }
        },
    }


def _open_joint_start(np, edf, omega):
    """Harmonic coefficients of the linear steady state with the joint open (k only)."""
    X = F0 / complex(K - M * omega**2, C * omega)
    x0 = np.zeros(len(edf))
    x0[_index(edf, 1, "c")] = X.real  # x = Re(X e^{i theta}) = Xr cos - Xi sin
    x0[_index(edf, 1, "s")] = -X.imag
    return x0


def _index(edf, h, cs):
    rows = edf.index[(edf["harm"] == h) & (edf["cs"] == cs)]
    return int(rows[0])


def _release(maestro):
    """Each Maestro adds a stream handler to a new logger; drop it (outside the timing)."""
    for handler in list(maestro.logger.handlers):
        maestro.logger.removeHandler(handler)


def _attempt(pyHarm, np, omega, mu_n0, harmonics, samples, start):
    """Build the Maestro (system + analysis) and solve; (maestro, seconds of the build)."""
    t0 = time.perf_counter()
    maestro = pyHarm.Maestro(_input(np, omega, mu_n0, harmonics, samples))
    build = time.perf_counter() - t0
    x0 = None if start == "linear_stuck" else _open_joint_start(np, maestro.system.expl_dofs, omega)
    maestro.operate(x0=x0)
    return maestro, build


def solve_point(pyHarm, np, omega, mu_n0, harmonics, samples):
    """One independent point: pyHarm's default start, then the open-joint start if needed.
    Returns (seconds, the last Maestro, [(start, accepted, solver status, iterations,
    seconds of that attempt, seconds of its Maestro build)])."""
    t0 = time.perf_counter()
    tries = []
    maestro = None
    for start in ("linear_stuck", "linear_open"):
        t1 = time.perf_counter()
        maestro, build = _attempt(pyHarm, np, omega, mu_n0, harmonics, samples, start)
        sol = maestro.nls["point"].SolList[-1]
        tries.append(
            (
                start,
                bool(sol.flag_accepted),
                int(sol.status_solver),
                int(sol.iter_numb),
                time.perf_counter() - t1,
                build,
            )
        )
        if sol.flag_accepted:
            break
    seconds = time.perf_counter() - t0
    return seconds, maestro, tries


def _amplitudes(np, edf, x, harmonics):
    """Half peak-to-peak of x(theta) = a0 + sum(a_h cos h theta + b_h sin h theta), from a fine
    sampling refined by Newton steps on x'(theta) = 0, and the first-harmonic amplitude."""
    h = np.arange(1, harmonics + 1)
    a = np.array([x[_index(edf, j, "c")] for j in h])
    b = np.array([x[_index(edf, j, "s")] for j in h])
    theta = np.linspace(0.0, 2 * np.pi, 4096, endpoint=False)
    xt = np.cos(np.outer(theta, h)) @ a + np.sin(np.outer(theta, h)) @ b

    def refine(t):
        for _ in range(8):
            c, s = np.cos(h * t), np.sin(h * t)
            d1 = float(np.sum(h * (-a * s + b * c)))
            d2 = float(np.sum(h**2 * (-a * c - b * s)))
            if d2 == 0.0:
                break
            t -= d1 / d2
        return float(np.sum(a * np.cos(h * t) + b * np.sin(h * t)))

    hi = max(float(xt.max()), refine(theta[int(np.argmax(xt))]))
    lo = min(float(xt.min()), refine(theta[int(np.argmin(xt))]))
    return 0.5 * (hi - lo), math.hypot(a[0], b[0])


def _message(tries, caught):
    parts = []
    for start, ok, status, iters, _, _ in tries:
        parts.append(
            f"{start} start: {'converged' if ok else 'not converged'} "
            f"(solver status {status}, {iters} Newton iterations)"
        )
    msg = "; ".join(parts)
    if caught:
        msg += "; warnings: " + " | ".join(sorted(caught))
    return msg


def run_point(pyHarm, np, omega, mu_n0, harmonics, samples, repeats):
    point = {
        "omega": omega,
        "mu_n0": mu_n0,
        "harmonics": harmonics,
        "samples": samples,
        "amp": None,
        "amp_h1": None,
        "seconds_median": None,
        "seconds_all": [],
        "converged": False,
        "message": "",
        "start": None,
        "newton_iterations": None,
        "seconds_last_attempt_median": None,
        "build_seconds_median": None,
    }
    caught = set()
    try:
        with warnings.catch_warnings(record=True) as w:
            warnings.simplefilter("always")
            _, maestro, tries = solve_point(pyHarm, np, omega, mu_n0, harmonics, samples)  # warm-up
            _release(maestro)
            times, last_attempt, builds = [], [], []
            for i in range(repeats):
                seconds, last, tries = solve_point(pyHarm, np, omega, mu_n0, harmonics, samples)
                times.append(seconds)
                last_attempt.append(tries[-1][4])
                builds.append(sum(t[5] for t in tries))
                if i != repeats - 1:
                    _release(last)
        caught = {f"{x.category.__name__}: {x.message}" for x in w}
        sol = last.nls["point"].SolList[-1]
        edf = last.system.expl_dofs
        x = np.asarray(sol.x, dtype=float)
        if len(x) != len(edf) + 1:
            raise RuntimeError(f"solution has {len(x)} entries, expected {len(edf)} dofs + omega")
        if abs(x[-1] - omega) > 1e-12:
            raise RuntimeError(f"solution frequency {x[-1]!r} differs from omega {omega!r}")
        amp, amp_h1 = _amplitudes(np, edf, x[:-1], harmonics)
        converged = bool(sol.flag_accepted) and bool(np.all(np.isfinite(x)))
        point.update(
            amp=amp,
            amp_h1=amp_h1,
            seconds_all=times,
            seconds_median=float(np.median(times)),
            converged=converged,
            message=_message(tries, caught),
            start=tries[-1][0] if converged else None,
            newton_iterations=[t[3] for t in tries],
            seconds_last_attempt_median=float(np.median(last_attempt)),
            build_seconds_median=float(np.median(builds)),
        )
        _release(last)
    except Exception as exc:  # noqa: BLE001 -- recorded in the point, never dropped
        tb = traceback.format_exc().strip().splitlines()
        point["message"] = f"{type(exc).__name__}: {exc} [{' / '.join(tb[-3:])}]"
    return point


def main(argv):
    if len(argv) != 2:
        print("usage: python run_pyharm.py OUT.json", file=sys.stderr)
        return 2
    out = argv[1]
    scratch = _isolate_pyharm_files()
    try:
        t0 = time.perf_counter()
        try:
            import jax
            import numba
            import numpy as np
            import pyHarm
        except Exception:  # noqa: BLE001 -- reported as exit status 3 (stage "import")
            traceback.print_exc()
            return 3
        import_seconds = time.perf_counter() - t0
        logging.disable(logging.INFO)  # pyHarm logs a banner and INFO lines on every Maestro
        # cold: the very first solve of this process (numba compiles pyHarm's Jenkins kernels
        # here, or loads them from its on-disk cache after the first run in this venv)
        t0 = time.perf_counter()
        _, maestro, _ = solve_point(pyHarm, np, OMEGAS[0], MU_N0[0], 1, 256)
        first_solve_seconds = time.perf_counter() - t0
        _release(maestro)
        points = []
        for harmonics, samples in CONFIGS:
            for mu_n0 in MU_N0:
                for omega in OMEGAS:
                    p = run_point(pyHarm, np, omega, mu_n0, harmonics, samples, REPEATS)
                    points.append(p)
                    print(
                        f"[pyharm] H={harmonics} nti={samples} mu_n0={mu_n0} omega={omega}: "
                        f"converged={p['converged']} amp={p['amp']} "
                        f"median={p['seconds_median']}",
                        file=sys.stderr,
                        flush=True,
                    )
        result = {
            "pyharm_version": pyHarm.__version__,
            "jax_version": jax.__version__,
            "numba_version": numba.__version__,
            "numpy_version": np.__version__,
            "python": platform.python_version(),
            "import_seconds": import_seconds,
            "first_solve_seconds": first_solve_seconds,
            "repeats": REPEATS,
            "points": points,
            "notes": (
                "pyHarm FRF analysis used as a single-frequency solve: corrector "
                "'nocontinuation' at puls_start = omega, solver 'NewtonRaphson' (defaults: "
                "tol_residual 1e-8, tol_delta_x 1e-8, max_iter 300), stopper 'solnumber' with "
                "max_solutions 1; system nh = harmonics (harmonics 0..H, like tfd-fast), nti = "
                "samples; Jenkins k = kd, mu = mu_n0, N0 = 1, analytical Jacobian. Start: "
                "pyHarm's default (linear solution, joint stuck); if Newton fails, a second "
                "solve from the linear solution with the joint open (k only). seconds = "
                "Maestro(input dict) + operate() for one point, both attempts when there are "
                "two (seconds_last_attempt_median: the last attempt alone; build_seconds_median: the "
                "Maestro construction part); one warm-up then the "
                "median of the repeats; INFO logging disabled. "
                "amp = half peak-to-peak of x(theta) from the harmonics (sampled at 4096 points, "
                "extrema refined by Newton); amp_h1 = hypot of the first-harmonic cos/sin "
                "terms. import_seconds: import of numpy, jax, numba and pyHarm; "
                "first_solve_seconds: the first solve of the process, before any warm-up "
                "(includes numba compilation or cache loading)."
            ),
        }
        tmp = out + ".tmp"
        with open(tmp, "w") as f:
            json.dump(result, f, indent=2)
        os.replace(tmp, out)
        return 0
    finally:
        shutil.rmtree(scratch, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main(sys.argv))
