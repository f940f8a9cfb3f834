"""The 849 paper points, every result field, dumped and compared bit for bit (issue 23).

    python -m benchmarks.paper_points dump FILE.npz     # every field of every point
    python -m benchmarks.paper_points compare A.npz B.npz

The points: the Fig. 4 grid (one-DOF, 6 loads x 13 frequencies) and a Fig. 11 grid (tunable,
mu_n0 in {-0.2, 1, 2, 5, 10} x 41 frequencies, 0.6 to 1.4 by 0.02), each from rest, swept up
and swept down: 3 x (78 + 205) = 849 steady states by time integration. A refactoring that
claims "results do not move" dumps before and after and compares: floats bit for bit (NaN equal
to NaN), strings and booleans equal. Run with the package to test on the path (PYTHONPATH).
"""

import dataclasses
import sys

import numpy as np

FIG04 = dict(m=1.0, c=0.01, k=0.9, f0=1.0, kd=0.1, mu_gamma=0.1)
FIG04_LOADS = (-0.2, 0.1, 0.5, 1.0, 2.0, 5.0)
FIG04_OMEGAS = np.round(np.arange(0.92, 1.04 + 1e-9, 0.01), 10)
FIG11 = dict(m=1.0, c=0.1, k=0.9, f0=1.0, kd=0.09, kd1=0.01, md=0.111, mu_gamma=0.01)
FIG11_LOADS = (-0.2, 1.0, 2.0, 5.0, 10.0)
FIG11_OMEGAS = np.round(np.arange(0.6, 1.4 + 1e-9, 0.02), 10)


def _models():
    import tfd_fast as tfd

    for mu_n0 in FIG04_LOADS:
        yield f"fig04 mu_n0={mu_n0}", tfd.OneDof(mu_n0=mu_n0, **FIG04), FIG04_OMEGAS
    for mu_n0 in FIG11_LOADS:
        yield f"fig11 mu_n0={mu_n0}", tfd.Tunable(mu_n0=mu_n0, **FIG11), FIG11_OMEGAS


def points():
    """(label, SteadyState) for each of the 849 points, in a fixed order."""
    import tfd_fast as tfd

    for name, model, omegas in _models():
        for omega in omegas:
            yield f"{name} rest omega={omega}", tfd.steady_state(model, float(omega))
        for direction in ("up", "down"):
            for r in tfd.sweep(model, omegas, direction=direction):
                yield f"{name} {direction} omega={r.omega}", r


def _flat(value):
    """A field as a 1-D array of float64 (numbers, arrays) or a string (text, None)."""
    if value is None:
        return "None"
    try:
        return np.atleast_1d(np.asarray(value, dtype=float)).ravel()
    except (TypeError, ValueError):  # None, a joint state's name, a tuple of them
        return repr(value)


def dump(path):
    fields = {}
    labels = []
    for label, r in points():
        labels.append(label)
        for f in dataclasses.fields(r):
            fields.setdefault(f.name, []).append(_flat(getattr(r, f.name)))
    out = {"labels": np.array(labels)}
    for name, values in fields.items():
        if all(isinstance(v, str) for v in values):
            out[name] = np.array(values)
        else:  # ragged per-DOF arrays become one object array of repr strings and floats
            out[name] = np.array([v if isinstance(v, str) else v.tobytes().hex() for v in values])
    np.savez(path, **out)
    print(f"{len(labels)} points, {len(fields)} fields -> {path}")


def _values(entry):
    """A stored field's numbers (a float's repr, or a per-DOF array's bytes in hex), or None."""
    try:
        return np.array([float(entry)])
    except ValueError:
        try:
            return np.frombuffer(bytes.fromhex(entry), dtype=float)
        except ValueError:
            return None


def _largest_change(a_entries, b_entries):
    """The largest |a - b| / max(|a|) over the points (None where they are not numbers)."""
    worst = 0.0
    for x, y in zip(a_entries, b_entries):
        u, v = _values(x), _values(y)
        if u is None or v is None or u.shape != v.shape:
            return None
        with np.errstate(invalid="ignore"):
            scale = np.max(np.abs(u[np.isfinite(u)]), initial=0.0) or 1.0
            d = np.abs(u - v)[np.isfinite(u) & np.isfinite(v)]
        worst = max(worst, float(np.max(d, initial=0.0)) / scale)
    return worst


def compare(a_path, b_path):
    a, b = np.load(a_path), np.load(b_path)
    if list(a["labels"]) != list(b["labels"]):
        print("the point lists differ")
        return 1
    bad = 0
    for name in sorted(set(a.files) | set(b.files)):
        if name not in a.files or name not in b.files:
            print(f"field {name}: only in {'A' if name in a.files else 'B'}")
            bad += 1
            continue
        diff = np.flatnonzero(a[name] != b[name])
        if diff.size:
            bad += 1
            worst = _largest_change(a[name][diff], b[name][diff])
            print(
                f"field {name}: {diff.size} points differ, first {a['labels'][diff[0]]}"
                + ("" if worst is None else f", largest change {worst:.2e} of the point's size")
            )
    print(
        f"{len(a['labels'])} points: "
        + ("every field bit for bit the same" if not bad else f"{bad} fields differ")
    )
    return 1 if bad else 0


if __name__ == "__main__":
    if len(sys.argv) == 3 and sys.argv[1] == "dump":
        dump(sys.argv[2])
    elif len(sys.argv) == 4 and sys.argv[1] == "compare":
        sys.exit(compare(sys.argv[2], sys.argv[3]))
    else:
        sys.exit(__doc__)
