"""The claims report: each quantitative statement of the paper, the numbers from the tables that
bear on it, and the checks those numbers pass or fail. Nothing here is typed in: every number is
computed from the Parquet tables that ``make paper`` writes (see paper.PAPER_STUDIES), and every
peak is the located peak of its curve (tfd_fast/peaks.py), shown next to the largest value on
the table's grid ("grid / located").

A claim is split into the parts it asserts; each part is a check on the numbers shown. The
verdict is a function of the checks alone (``verdict``): all hold, confirmed; none holds,
refuted; otherwise partly.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd

from tfd_fast.report.peaks import peaks_table

CONFIRMED, REFUTED, PARTLY = "confirmed", "refuted", "partly"
# the paper's omega grid step: the resolution at which it reads where a peak is
PAPER_GRID_STEP = 0.01
# relative difference below which two curves are "the same curve"
SAME = 1e-6


class _Tables:
    def __init__(self, folder):
        self.folder = Path(folder)
        self._cache = {}

    def path(self, name):
        path = self.folder / f"{name}.parquet"
        if not path.exists():
            raise FileNotFoundError(f"{path}: missing; run `tfd run studies/{name}.yaml`")
        return path

    def __call__(self, name):
        if name not in self._cache:
            self._cache[name] = pd.read_parquet(self.path(name))
        return self._cache[name]

    def optimum_load(self, mu_gamma):
        """The nominal optimum mu_n0 that the design study design_load located for this
        mu_gamma (<folder>/design_load.json), or None where it has not run."""
        path = self.folder / "design_load.json"
        if not path.exists():
            return None
        for run in json.loads(path.read_text())["runs"]:
            if run["params"].get("mu_gamma") == mu_gamma and "optimum" in run:
                return float(run.get("nominal_optimum", run["optimum"])["params"]["mu_n0"])
        return None

    def peaks(self, name):
        key = name + ".peaks"
        if key not in self._cache:
            self._cache[key] = peaks_table(self.path(name))
        return self._cache[key]


def verdict(parts):
    """confirmed if every checked part holds, refuted if none does, else partly."""
    held = [bool(ok) for _, ok in parts]
    if not held:
        raise ValueError("a claim needs at least one checked part")
    return CONFIRMED if all(held) else (REFUTED if not any(held) else PARTLY)


def _row(figure, claim, numbers, parts):
    checks = "; ".join(f"{text}: {'yes' if ok else 'no'}" for text, ok in parts)
    return {
        "figure": figure,
        "claim": claim,
        "numbers": f"{numbers}. Checks: {checks}",
        "verdict": verdict(parts),
        "parts": [(text, bool(ok)) for text, ok in parts],
    }


def _fmt(x, digits=4):
    return f"{x:.{digits}g}"


def _pair(grid, located):
    return f"{_fmt(grid)} / {_fmt(located)}"


def _located(peaks, lo=-math.inf, hi=math.inf):
    """The highest located peak with lo < omega < hi: (omega, amp)."""
    p = peaks[(peaks.omega > lo) & (peaks.omega < hi)]
    if not len(p):
        return math.nan, math.nan
    best = p.loc[p.amp.idxmax()]
    return float(best.omega), float(best.amp)


def _grid_max(df, lo=-math.inf, hi=math.inf):
    d = df[(df.omega > lo) & (df.omega < hi)]
    best = d.loc[d.amp.idxmax()]
    return float(best.omega), float(best.amp)


def optimum_load_claim(fig, mu_gamma, grid, located, optimum=None):
    """grid, located: {mu_n0: peak amplitude} on the table's grid and located on the curve;
    optimum: the optimum load located by tfd.optimize (the design study design_load), or None.
    Where it is given, the verdict on where the optimum lies follows from it, not from the
    sampled loads (Fig. 5: it lies at 2.37, beyond 2, where the paper says the peak rises)."""
    loads = sorted(located)
    a = [located[mu] for mu in loads]
    sampled = loads[int(np.argmin(a))]
    falling = [mu for mu in loads if mu <= 1.0]
    rising = [mu for mu in loads if mu >= 2.0]
    parts = [
        (
            "the located peak falls from mu N0 = " + " to ".join(_fmt(mu) for mu in falling),
            all(located[x] > located[y] for x, y in zip(falling, falling[1:])),
        ),
        (
            "it rises from mu N0 = " + " to ".join(_fmt(mu) for mu in rising),
            all(located[x] < located[y] for x, y in zip(rising, rising[1:])),
        ),
        (
            f"the lowest of the sampled loads is at mu N0 = 1 or 2 (it is at {_fmt(sampled)})"
            if optimum is None
            else f"the located optimum (tfd.optimize) lies in 1 <= mu N0 <= 2 (it is at {_fmt(optimum)})",
            sampled in (1.0, 2.0) if optimum is None else 1.0 <= optimum <= 2.0,
        ),
    ]
    nums = ", ".join(f"{_fmt(mu)}: {_pair(grid[mu], located[mu])}" for mu in loads)
    return _row(
        fig,
        f"An optimum normal load exists for the peak amplitude (mu gamma = "
        f"{mu_gamma}): the peak falls until mu N0 = 1 and rises beyond 2",
        f"peak A per mu N0 (grid / located): {nums}",
        parts,
    )


def claim_optimum_load(t, fig, mu_gamma):
    df = t(fig)
    df = df[(df.mu_n0 > 0) & (df.status == "ok")]
    pk = t.peaks(fig)
    grid = {mu: _grid_max(g)[1] for mu, g in df.groupby("mu_n0")}
    located = {mu: _located(pk[pk.mu_n0 == mu])[1] for mu in grid}
    return optimum_load_claim(fig, mu_gamma, grid, located, t.optimum_load(mu_gamma))


def stuck_peak_claim(fig, stuck_share, slips_at, grid_omega, located_omega, target):
    slips = (
        f"; it slips at omega = {', '.join(_fmt(w) for w in slips_at)}, where the stuck "
        "response would need a joint force above mu N0"
        if len(slips_at)
        else ""
    )
    parts = [
        ("always stuck at every grid point", stuck_share == 1.0),
        (
            f"the located peak within the paper's grid step {PAPER_GRID_STEP} of sqrt((K + Kd)/M)",
            abs(located_omega - target) <= PAPER_GRID_STEP,
        ),
    ]
    return _row(
        fig,
        "At mu N0 = 5 the mass always sticks and the peak moves to sqrt((K + Kd)/M)",
        f"always stuck at {100 * stuck_share:.0f} % of the grid points{slips}; peak at "
        f"omega = {_pair(grid_omega, located_omega)} (grid / located), sqrt((K + Kd)/M) "
        f"= {_fmt(target)}",
        parts,
    )


def claim_stuck_peak(t, fig):
    s = t(fig)
    s = s[s.mu_n0 == 5.0]
    pk = t.peaks(fig)
    target = math.sqrt((s.k.iloc[0] + s.kd.iloc[0]) / s.m.iloc[0])
    return stuck_peak_claim(
        fig,
        float(s.always_stuck.mean()),
        sorted(s.omega[~s.always_stuck]),
        _grid_max(s)[0],
        _located(pk[pk.mu_n0 == 5.0])[0],
        target,
    )


def _ti_hbm_gap(df):
    df = df[(df.mu_n0 > 0) & (df.status == "ok") & (df.sweep == "up")]
    both = df.pivot_table(index=["mu_n0", "omega"], columns="method", values="amp")
    return ((both["hbm"] - both["ti"]).abs() / both["ti"]).dropna()


def hbm_gap_claim(weak, strong):
    """weak, strong: (max, mean) of |A_hbm - A_ti| / A_ti at mu gamma 0.01 and 0.6."""
    parts = [
        ("the largest difference grows", strong[0] > weak[0]),
        ("the mean difference grows", strong[1] > weak[1]),
    ]
    return _row(
        "fig06, fig07",
        "HBM and time integration differ more as the coupling grows",
        f"abs(A_hbm - A_ti) / A_ti on the grid, mu N0 > 0: mu gamma 0.01: max "
        f"{_fmt(weak[0], 3)}, mean {_fmt(weak[1], 3)}; mu gamma 0.6: max "
        f"{_fmt(strong[0], 3)}, mean {_fmt(strong[1], 3)}",
        parts,
    )


def claim_hbm_gap(t):
    weak, strong = _ti_hbm_gap(t("fig06")), _ti_hbm_gap(t("fig07"))
    return hbm_gap_claim((weak.max(), weak.mean()), (strong.max(), strong.mean()))


def bare_peak(m, c, k, f0):
    """Closed-form resonance peak of the linear blade m x'' + c x' + k x = f0 cos(omega t):
    max over omega of f0 / sqrt((k - m omega^2)^2 + (c omega)^2)."""
    return f0 / (c * math.sqrt((k - c * c / (4 * m)) / m))


def no_damper_claim(fig, closes, grid_peak, located_peak, bare, gap):
    parts = [
        (f"the curve is the bare blade's on the grid (to {SAME:g})", gap < SAME),
        ("its located peak is the bare blade's", abs(located_peak - bare) < SAME * bare),
    ]
    return _row(
        fig,
        'mu N0 = -0.2 is "the system without friction damper"',
        f"the contact closes where u > 0.2/(mu gamma Kd) = {_fmt(closes)}; the mu N0 = "
        f"-0.2 curve peaks at A = {_pair(grid_peak, located_peak)} (grid / located), the "
        f"bare blade at {_fmt(bare)} (closed form); the curves differ by up to "
        f"{100 * gap:.3g} % on the grid",
        parts,
    )


def claim_no_damper(t, fig):
    df = t(fig)
    a = df[df.mu_n0 == -0.2].set_index("omega")
    bare = t("bare_blade")
    bare = bare[(bare.c == a.c.iloc[0]) & (bare.method == "hbm")].set_index("omega")["amp"]
    common = a.index.intersection(bare.index)
    gap = float(((a.loc[common, "amp"] - bare.loc[common]).abs() / bare.loc[common]).max())
    pk = t.peaks(fig)
    r = a.iloc[0]
    return no_damper_claim(
        fig,
        0.2 / (r.mu_gamma * r.kd),
        float(a.amp.max()),
        _located(pk[pk.mu_n0 == -0.2])[1],
        bare_peak(r.m, r.c, r.k, r.f0),
        gap,
    )


def identical_claim(gap, stuck):
    parts = [("the curves agree to 1e-3", gap < 1e-3), ("both always stuck at every omega", stuck)]
    return _row(
        "fig11",
        "mu N0 = 5 and 10 are almost identical: the mass sticks all the time (a pure vibration absorber)",
        f"largest relative difference of A: {_fmt(gap, 3)}; always stuck at every omega for both: {stuck}",
        parts,
    )


def _two(two, mu):
    (g_lo, g_hi), (l_lo, l_hi) = two[mu]
    return f"mu N0 = {_fmt(mu)}: {_pair(g_lo, l_lo)} and {_pair(g_hi, l_hi)}"


def slip_lowers_claim(two):
    """two: {mu_n0: ((grid lower, grid upper), (located lower, located upper))} peaks."""
    parts = [
        (f"mu N0 = {_fmt(mu)}, {side} peak below mu N0 = 5's", two[mu][1][i] < two[5.0][1][i])
        for mu in (1.0, 2.0)
        for i, side in enumerate(("lower", "upper"))
    ]
    return _row(
        "fig11",
        "At mu N0 = 1 and 2 both peaks are lower than those of mu N0 = 5 and 10 (energy dissipated by slip)",
        "lower and upper peak (grid / located): " + "; ".join(_two(two, mu) for mu in (1.0, 2.0, 5.0)),
        parts,
    )


def below_bare_claim(two, bare):
    """bare: (grid, located) single peak of the no-damper case (mu N0 = -0.2)."""
    parts = [(f"both peaks of mu N0 = {_fmt(mu)} below it", max(two[mu][1]) < bare[1]) for mu in (1.0, 2.0)]
    return _row(
        "fig11",
        "The two peaks of mu N0 = 1 and 2 are lower than the single peak of the no-damper case",
        f"no-damper (mu N0 = -0.2) peak {_pair(*bare)} (grid / located); "
        + "; ".join(_two(two, mu) for mu in (1.0, 2.0)),
        parts,
    )


def best_load_claim(highest):
    """highest: {mu_n0: (grid, located)} highest peak of each load."""
    best = min(highest, key=lambda mu: highest[mu][1])
    return _row(
        "fig11",
        "mu N0 = 2 shows the best result among the loads",
        "highest peak per load (grid / located): "
        + ", ".join(f"{_fmt(mu)}: {_pair(*v)}" for mu, v in sorted(highest.items())),
        [(f"the lowest highest peak at mu N0 = 2 (it is at {_fmt(best)})", best == 2.0)],
    )


def absorber_claim(omega_b, a_b, bare_b):
    return _row(
        "fig11",
        "Near the tuning frequency the response is reduced significantly (absorber effect)",
        f"at omega_b = {_fmt(omega_b)} (interpolated on the grid): A = {_fmt(a_b)} at "
        f"mu N0 = 2 against {_fmt(bare_b)} without damper ({_fmt(bare_b / a_b, 3)} times "
        "lower)",
        [("more than 5 times lower", a_b < 0.2 * bare_b)],
    )


def fig11_claims(t):
    df = t("fig11")
    df = df[df.sweep == "up"]
    pk = t.peaks("fig11")
    pk = pk[pk.sweep == "up"]
    omega_b = math.sqrt(df.k.iloc[0] / df.m.iloc[0])
    by = {mu: g for mu, g in df.groupby("mu_n0")}
    a5, a10 = by[5.0].set_index("omega").amp, by[10.0].set_index("omega").amp
    gap = float(((a5 - a10).abs() / a10).max())
    stuck = bool(by[5.0].always_stuck.all() and by[10.0].always_stuck.all())
    two = {}
    for mu, g in by.items():
        p = pk[pk.mu_n0 == mu]
        two[mu] = (
            (_grid_max(g, hi=omega_b)[1], _grid_max(g, lo=omega_b)[1]),
            (_located(p, hi=omega_b)[1], _located(p, lo=omega_b)[1]),
        )
    bare = (_grid_max(by[-0.2])[1], _located(pk[pk.mu_n0 == -0.2])[1])
    highest = {mu: (max(v[0]), max(v[1])) for mu, v in two.items() if mu > 0}
    a_b = float(np.interp(omega_b, by[2.0].omega, by[2.0].amp))
    bare_b = float(np.interp(omega_b, by[-0.2].omega, by[-0.2].amp))
    return [
        identical_claim(gap, stuck),
        slip_lowers_claim(two),
        below_bare_claim(two, bare),
        best_load_claim(highest),
        absorber_claim(omega_b, a_b, bare_b),
    ]


def tuner_claim(ratios):
    """ratios: [(md, omega_d, A_d / A at the grid point nearest omega_d)]."""
    return _row(
        "fig12",
        "The tuner moves with much higher amplitude than the blade, especially around the tuning frequency",
        "at the grid point nearest omega_d: "
        + "; ".join(f"Md = {_fmt(md)} (omega_d = {_fmt(wd)}): A_d/A = {_fmt(r, 3)}" for md, wd, r in ratios),
        [(f"A_d/A > 3 at Md = {_fmt(md)}", r > 3) for md, _, r in ratios],
    )


def claim_tuner_moves_more(t):
    df = t("fig12")
    ratios = []
    for md, g in df[df.sweep == "up"].groupby("md"):
        omega_d = math.sqrt((g.kd.iloc[0] + g.kd1.iloc[0]) / md)
        row = g.iloc[(g.omega - omega_d).abs().argmin()]
        ratios.append((md, omega_d, row.amp_tuner / row.amp))
    return tuner_claim(ratios)


def size_claim(sizes, conventional):
    """sizes: [(name, grid peak, located peak)] from the smallest tuner to the largest;
    conventional: (grid, located) peak of the conventional damper."""
    parts = [(f"{b[0]} below {a[0]}", b[2] < a[2]) for a, b in zip(sizes, sizes[1:])]
    return _row(
        "fig16",
        "The damper's effect grows with the stiffness and mass (the size) of the tuner",
        "peak blade amplitude by size (grid / located): "
        + ", ".join(f"{name}: {_pair(g, loc)}" for name, g, loc in sizes)
        + f"; conventional damper (1 dof): {_pair(*conventional)}",
        parts,
    )


def claim_size(t):
    df = t("fig16")
    df = df[df.sweep == "up"]
    pk = t.peaks("fig16")
    pk = pk[pk.sweep == "up"]
    order = sorted(df.case.unique(), key=lambda c: float(c.strip().rstrip("%")))
    sizes = [(c.strip(), _grid_max(df[df.case == c])[1], _located(pk[pk.case == c])[1]) for c in order]
    conv = t("conventional")
    keep = (conv.mu_n0 == 2.0) & (conv.c == df.c.iloc[0])
    cpk = t.peaks("conventional")
    cpk = cpk[(cpk.mu_n0 == 2.0) & (cpk.c == df.c.iloc[0])]
    return size_claim(sizes, (_grid_max(conv[keep])[1], _located(cpk)[1]))


def cycles_claim(settled, periods, median_solver):
    """settled: cycles from rest after which the per-cycle amplitude stays within 0.1 % of its
    final value (None: not within the table's ``periods``)."""
    if settled is None:
        nums = f"from rest, not settled to 0.1 % within the {periods} cycles of the table"
        parts = [("settled within 200 cycles", False)]
    else:
        nums = (
            f"from rest, the blade's amplitude per cycle stays within 0.1 % of its final "
            f"value after {settled} cycles"
        )
        parts = [("settled within 200 cycles", settled <= 200), ("not before 150 cycles", settled >= 150)]
    return _row(
        "fig10",
        "Converged responses are attained after 150-200 cycles",
        f"{nums}; tfd-fast's shooting solver needs a median of {_fmt(median_solver, 3)} "
        "periods per converged point of Fig. 11 (residual 1e-8)",
        parts,
    )


def claim_cycles(t):
    h = t("fig10")
    per = h.groupby("period").x.agg(lambda x: 0.5 * (x.max() - x.min()))
    off = (per - per.iloc[-1]).abs() / per.iloc[-1]
    settled = int(off[off > 1e-3].index.max() + 1) if (off > 1e-3).any() else 0
    return cycles_claim(
        None if settled >= len(per) - 1 else settled, len(per), float(t("fig11").periods.median())
    )


def claims(folder):
    t = _Tables(folder)
    rows = [
        claim_optimum_load(t, "fig04", 0.1),
        claim_optimum_load(t, "fig05", 0.6),
        claim_stuck_peak(t, "fig04"),
        claim_stuck_peak(t, "fig05"),
        claim_hbm_gap(t),
        claim_no_damper(t, "fig04"),
        claim_no_damper(t, "fig05"),
    ]
    rows += fig11_claims(t)
    rows += [claim_tuner_moves_more(t), claim_size(t), claim_cycles(t)]
    return rows, t


def write_report(folder="results", names=None):
    """Write <folder>/REPORT.md from the tables; returns its path and the claim rows."""
    rows, t = claims(folder)
    lines = [
        "# The paper's claims against tfd-fast's tables",
        "",
        "Lee, Berger & Kim, *Feasibility study of a tunable friction damper*. Every number "
        "below is computed from the Parquet tables in this folder by `tfd report` "
        "(tfd_fast/report.py); the studies that made them are in `studies/`. A peak is "
        'given as "grid / located": the largest value on the table\'s omega grid (the '
        "paper's grid for Figs. 4 and 5), then the peak located on the curve "
        "(tfd_fast/peaks.py, kept in `<study>.peaks.parquet`); the checks use the located "
        "one. Each claim is split into the parts it asserts; the verdict follows from "
        "their checks: all hold, confirmed; none, refuted; otherwise partly.",
        "",
        "| figure | claim of the paper | what the tables say | verdict |",
        "|---|---|---|---|",
    ]
    for r in rows:
        lines.append(f"| {r['figure']} | {r['claim']} | {r['numbers']} | **{r['verdict']}** |")
    counts = {v: sum(r["verdict"] == v for r in rows) for v in (CONFIRMED, PARTLY, REFUTED)}
    lines += ["", f"{counts[CONFIRMED]} confirmed, {counts[PARTLY]} partly, {counts[REFUTED]} refuted.", ""]
    bad = []
    for name in names or []:
        try:
            df = t(name)
        except FileNotFoundError:
            continue
        if "status" in df:
            n = int((df.status != "ok").sum())
            if n:
                kinds = ", ".join(f"{k} {v}" for k, v in df.status[df.status != "ok"].value_counts().items())
                bad.append(f"- {name}: {n} of {len(df)} points not ok ({kinds})")
        peaks = t._cache.get(name + ".peaks")
        if peaks is not None and (peaks.status == "not_converged").any():
            bad.append(
                f"- {name}: {int((peaks.status == 'not_converged').sum())} located peaks "
                "with a refinement point that did not converge (the best converged "
                "value is shown)"
            )
    lines += ["## Points that are not a converged steady state (grids and located peaks)", ""]
    lines += bad or ["- none"]
    path = Path(folder) / "REPORT.md"
    path.write_text("\n".join(lines) + "\n")
    return path, rows
