"""Peer benchmark: pyHarm (PyPI ``pyHarm-os``) on a multi-DOF structure with several Jenkins
contacts (the 4-sector bladed disk of tfd_fast.examples).

Run with the peer venv's python: ``python run_pyharm_structure.py IN.npz OUT.json``.
IN.npz (written by benchmarks/hbm_structures.py): M, C, K (n x n), force (complex, length n),
pairs (k x 2: the two DOFs of each contact, -1 for ground), kd, mu_n0 (length k; pyHarm's
Jenkins has a constant limit, so mu_gamma must be 0), omegas, configs (rows: harmonics,
time samples), repeats.

In pyHarm: one ``substructure`` (ndofs 1: one node per DOF, the full M, C, K), one
``GeneralOrderForcing`` per loaded DOF (ho = 1, amp = |force_i|, phi = -arg force_i: pyHarm's
load amp (cos phi cos theta + sin phi sin theta) = Re(force_i e^{i theta})), one ``Jenkins``
connector per contact between its two nodes (k = kd, mu = mu_n0, N0 = 1). Every point is an
independent fixed-frequency solve as in run_pyharm.py (``frf`` with the ``nocontinuation``
corrector, ``NewtonRaphson``, ``solnumber`` stopper, max_solutions 1), from pyHarm's own start
(the linear solution with the joints stuck); when it fails, from the linear solution with the
joints open. Time of a point = Maestro construction + operate(), all attempts.
"""

import json
import logging
import os
import platform
import shutil
import sys
import time
import traceback
import warnings

from run_pyharm import _isolate_pyharm_files, _release


def _input(np, data, omega, harmonics, samples):
    connectors = {}
    for i, f in enumerate(data["force"]):
        if abs(f) > 0:
            connectors[f"force{i}"] = {
                "type": "GOForcing",
                "connect": {"s": [i]},
                "dirs": [0],
                "amp": float(abs(f)),
                "ho": 1,
                "dto": 0,
                "phi": float(-np.angle(f)),
            }
    for j, (a, b) in enumerate(data["pairs"]):
        connect = [("s", [int(a)])] if b < 0 else [("s", [int(a)]), ("s", [int(b)])]
        connectors[f"joint{j}"] = {
            "type": "Jenkins",
            "connect": connect,
            "dirs": [0],
            "k": float(data["kd"][j]),
            "mu": float(data["mu_n0"][j]),
            "N0": 1.0,
        }
    return {
        "system": {"type": "Base", "nh": int(harmonics), "nti": int(samples)},
        "substructures": {
            "s": {
                "type": "substructure",
                "ndofs": 1,
                "matrix": {"M": data["M"], "C": data["C"], "K": data["K"]},
            }
        },
        "connectors": connectors,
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


def _open_start(np, data, edf, omega):
    """Coefficients of the linear steady state with every joint open (M, C, K only)."""
    Z = data["K"] - omega**2 * data["M"] + 1j * omega * data["C"]
    z = np.linalg.solve(Z, data["force"])
    x0 = np.zeros(len(edf))
    for i in range(len(z)):
        rows_c = edf.index[(edf["harm"] == 1) & (edf["cs"] == "c") & (edf["node_num"] == i)]
        rows_s = edf.index[(edf["harm"] == 1) & (edf["cs"] == "s") & (edf["node_num"] == i)]
        x0[int(rows_c[0])], x0[int(rows_s[0])] = z[i].real, -z[i].imag
    return x0


def _amps(np, edf, x, harmonics, n):
    """Half peak-to-peak of every DOF's x(theta), from 4096 samples."""
    theta = np.linspace(0.0, 2 * np.pi, 4096, endpoint=False)
    out = []
    for i in range(n):
        xt = np.zeros_like(theta)
        for h in range(0, harmonics + 1):
            for cs, fun in (("c", np.cos), ("s", np.sin)):
                rows = edf.index[(edf["harm"] == h) & (edf["cs"] == cs) & (edf["node_num"] == i)]
                if len(rows):
                    xt += x[int(rows[0])] * (fun(h * theta) if h else 1.0)
        out.append(0.5 * (xt.max() - xt.min()))
    return out


def solve_point(pyHarm, np, data, omega, harmonics, samples):
    t0 = time.perf_counter()
    tries = []
    for start in ("linear_stuck", "linear_open"):
        maestro = pyHarm.Maestro(_input(np, data, omega, harmonics, samples))
        x0 = None if start == "linear_stuck" else _open_start(np, data, maestro.system.expl_dofs, omega)
        maestro.operate(x0=x0)
        sol = maestro.nls["point"].SolList[-1]
        tries.append((start, bool(sol.flag_accepted), int(sol.iter_numb)))
        if sol.flag_accepted:
            break
        _release(maestro)
    return time.perf_counter() - t0, maestro, tries


def run_point(pyHarm, np, data, omega, harmonics, samples, repeats):
    point = {
        "omega": omega,
        "harmonics": harmonics,
        "samples": samples,
        "amps": None,
        "seconds_median": None,
        "seconds_all": [],
        "converged": False,
        "message": "",
    }
    try:
        with warnings.catch_warnings(record=True):
            warnings.simplefilter("always")
            _, maestro, _ = solve_point(pyHarm, np, data, omega, harmonics, samples)
            _release(maestro)
            times = []
            for i in range(repeats):
                seconds, last, tries = solve_point(pyHarm, np, data, omega, harmonics, samples)
                times.append(seconds)
                if i != repeats - 1:
                    _release(last)
        sol = last.nls["point"].SolList[-1]
        edf = last.system.expl_dofs
        x = np.asarray(sol.x, dtype=float)[:-1]
        point.update(
            amps=_amps(np, edf, x, harmonics, data["M"].shape[0]),
            seconds_all=times,
            seconds_median=float(np.median(times)),
            converged=bool(sol.flag_accepted) and bool(np.all(np.isfinite(x))),
            message="; ".join(
                f"{s}: {'converged' if ok else 'not converged'} ({it} iterations)" for s, ok, it in tries
            ),
        )
        _release(last)
    except Exception as exc:  # noqa: BLE001 -- recorded in the point
        tb = traceback.format_exc().strip().splitlines()
        point["message"] = f"{type(exc).__name__}: {exc} [{' / '.join(tb[-3:])}]"
    return point


def main(argv):
    if len(argv) != 3:
        print("usage: python run_pyharm_structure.py IN.npz OUT.json", file=sys.stderr)
        return 2
    scratch = _isolate_pyharm_files()
    try:
        try:
            import numpy as np
            import pyHarm
        except Exception:  # noqa: BLE001
            traceback.print_exc()
            return 3
        logging.disable(logging.INFO)
        with np.load(argv[1]) as f:
            data = {key: f[key] for key in f.files}
        points = []
        for harmonics, samples in data["configs"]:
            for omega in data["omegas"]:
                p = run_point(
                    pyHarm, np, data, float(omega), int(harmonics), int(samples), int(data["repeats"])
                )
                points.append(p)
                print(
                    f"[pyharm] H={harmonics} nti={samples} omega={omega}: "
                    f"converged={p['converged']} median={p['seconds_median']} "
                    f"{p['message'][:200]}",
                    file=sys.stderr,
                    flush=True,
                )
        result = {
            "pyharm_version": pyHarm.__version__,
            "numpy_version": np.__version__,
            "python": platform.python_version(),
            "points": points,
        }
        tmp = argv[2] + ".tmp"
        with open(tmp, "w") as f:
            json.dump(result, f, indent=2)
        os.replace(tmp, argv[2])
        return 0
    finally:
        shutil.rmtree(scratch, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main(sys.argv))
