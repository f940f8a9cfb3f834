"""The claims report: each quantitative statement of the paper, with the numbers from the tables
that confirm or refute it. Nothing here is typed in: every number is computed from the Parquet
tables that ``make paper`` writes (see paper.PAPER_STUDIES)."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

CONFIRMED, REFUTED, PARTLY = "confirmed", "refuted", "partly"


class _Tables:
    def __init__(self, folder):
        self.folder = Path(folder)
        self._cache = {}

    def __call__(self, name):
        if name not in self._cache:
            path = self.folder / f"{name}.parquet"
            if not path.exists():
                raise FileNotFoundError(f"{path}: missing; run `tfd run studies/{name}.yaml`")
            self._cache[name] = pd.read_parquet(path)
        return self._cache[name]


def _peaks(df, by, col="amp"):
    """Peak of ``col`` over omega, and where, per value of ``by``."""
    idx = df.groupby(by)[col].idxmax()
    return df.loc[idx].set_index(by)[[col, "omega"]]


def _fmt(x, digits=4):
    return f"{x:.{digits}g}"


def claim_optimum_load(t, fig, mu_gamma):
    df = t(fig)
    df = df[(df.mu_n0 > 0) & (df.status == "ok")]
    peaks = _peaks(df, "mu_n0")["amp"]
    best = float(peaks.idxmin())
    loads = list(peaks.index)
    interior = best not in (loads[0], loads[-1])
    verdict = CONFIRMED if interior and best in (1.0, 2.0) else (PARTLY if interior else REFUTED)
    nums = ", ".join(f"{_fmt(mu)}: {_fmt(a)}" for mu, a in peaks.items())
    return {"figure": fig, "claim": f"An optimum normal load exists for the peak amplitude "
            f"(mu gamma = {mu_gamma}): the peak falls until mu N0 = 1 and rises beyond 2",
            "numbers": f"peak A per mu N0: {nums}; the lowest at mu N0 = {_fmt(best)}",
            "verdict": verdict}


def claim_stuck_peak(t, fig):
    df = t(fig)
    s = df[df.mu_n0 == 5.0]
    stuck = float(s.always_stuck.mean())
    w_peak = float(s.loc[s.amp.idxmax(), "omega"])
    k, kd, m = s.k.iloc[0], s.kd.iloc[0], s.m.iloc[0]
    target = math.sqrt((k + kd) / m)
    step = float(np.min(np.diff(np.sort(s.omega.unique()))))
    at_peak = s.omega[~s.always_stuck]
    moved = abs(w_peak - target) <= step
    verdict = CONFIRMED if stuck == 1.0 and moved else (PARTLY if moved else REFUTED)
    slips = (f"; it slips at omega = {', '.join(_fmt(w) for w in sorted(at_peak))}, where the "
             f"stuck response would need a joint force above mu N0" if len(at_peak) else "")
    return {"figure": fig, "claim": "At mu N0 = 5 the mass always sticks and the peak moves to "
            "sqrt((K + Kd)/M)",
            "numbers": f"always stuck at {100 * stuck:.0f} % of the points{slips}; peak at omega "
            f"= {_fmt(w_peak)}, sqrt((K + Kd)/M) = {_fmt(target)} (grid step {_fmt(step)})",
            "verdict": verdict}


def _ti_hbm_gap(df):
    df = df[(df.mu_n0 > 0) & (df.status == "ok") & (df.sweep == "up")]
    both = df.pivot_table(index=["mu_n0", "omega"], columns="method", values="amp")
    return ((both["hbm"] - both["ti"]).abs() / both["ti"]).dropna()


def claim_hbm_gap(t):
    weak, strong = _ti_hbm_gap(t("fig06")), _ti_hbm_gap(t("fig07"))
    ok = strong.max() > weak.max() and strong.mean() > weak.mean()
    return {"figure": "fig06, fig07", "claim": "HBM and time integration differ more as the "
            "coupling grows",
            "numbers": f"|A_hbm - A_ti| / A_ti, mu N0 > 0: mu gamma 0.01: max {_fmt(weak.max(), 3)}, "
            f"mean {_fmt(weak.mean(), 3)}; mu gamma 0.6: max {_fmt(strong.max(), 3)}, mean "
            f"{_fmt(strong.mean(), 3)}",
            "verdict": CONFIRMED if ok else REFUTED}


def claim_no_damper(t, fig):
    df = t(fig)
    a = df[df.mu_n0 == -0.2].set_index("omega")
    bare = t("bare_blade")
    bare = bare[(bare.c == a.c.iloc[0]) & (bare.method == "hbm")].set_index("omega")["amp"]
    common = a.index.intersection(bare.index)
    gap = float(((a.loc[common, "amp"] - bare.loc[common]).abs() / bare.loc[common]).max())
    mg, kd = a.mu_gamma.iloc[0], a.kd.iloc[0]
    closes = 0.2 / (mg * kd)
    return {"figure": fig, "claim": "mu N0 = -0.2 is \"the system without friction damper\"",
            "numbers": f"the contact closes where u > 0.2/(mu gamma Kd) = {_fmt(closes)}; the "
            f"mu N0 = -0.2 curve peaks at A = {_fmt(a.amp.max())}; it differs from the bare blade "
            f"by up to {100 * gap:.3g} % on this grid",
            "verdict": CONFIRMED if gap < 1e-6 else REFUTED}


def _two_peaks(df, omega_b):
    lo = df[df.omega < omega_b]
    hi = df[df.omega > omega_b]
    return float(lo.amp.max()), float(hi.amp.max())


def fig11_claims(t):
    df = t("fig11")
    df = df[df.sweep == "up"]
    omega_b = math.sqrt(df.k.iloc[0] / df.m.iloc[0])
    by = {mu: g for mu, g in df.groupby("mu_n0")}
    rows = []
    a5, a10 = by[5.0].set_index("omega").amp, by[10.0].set_index("omega").amp
    gap = float(((a5 - a10).abs() / a10).max())
    stuck = bool(by[5.0].always_stuck.all() and by[10.0].always_stuck.all())
    rows.append({"figure": "fig11", "claim": "mu N0 = 5 and 10 are almost identical: the mass "
                 "sticks all the time (a pure vibration absorber)",
                 "numbers": f"largest relative difference of A: {_fmt(gap, 3)}; always stuck at "
                 f"every omega for both: {stuck}",
                 "verdict": CONFIRMED if gap < 1e-3 and stuck else REFUTED})
    p = {mu: _two_peaks(g, omega_b) for mu, g in by.items()}
    bare = float(by[-0.2].amp.max())
    below_stuck = all(p[mu][i] < p[5.0][i] for mu in (1.0, 2.0) for i in (0, 1))
    rows.append({"figure": "fig11", "claim": "At mu N0 = 1 and 2 both peaks are lower than those "
                 "of mu N0 = 5 and 10 (energy dissipated by slip)",
                 "numbers": "; ".join(f"mu N0 = {_fmt(mu)}: {_fmt(p[mu][0])} / {_fmt(p[mu][1])}"
                                      for mu in (1.0, 2.0, 5.0)),
                 "verdict": CONFIRMED if below_stuck else REFUTED})
    below_bare = [mu for mu in (1.0, 2.0) if max(p[mu]) < bare]
    rows.append({"figure": "fig11", "claim": "The two peaks of mu N0 = 1 and 2 are lower than the "
                 "single peak of the no-damper case",
                 "numbers": f"no-damper (mu N0 = -0.2) peak {_fmt(bare)}; highest peaks: "
                 + ", ".join(f"mu N0 = {_fmt(mu)}: {_fmt(max(p[mu]))}" for mu in (1.0, 2.0)),
                 "verdict": CONFIRMED if len(below_bare) == 2 else (PARTLY if below_bare else REFUTED)})
    worst = {mu: max(v) for mu, v in p.items() if mu > 0}
    best = min(worst, key=worst.get)
    rows.append({"figure": "fig11", "claim": "mu N0 = 2 shows the best result among the loads",
                 "numbers": "highest peak per load: " + ", ".join(
                     f"{_fmt(mu)}: {_fmt(a)}" for mu, a in sorted(worst.items()))
                 + f"; the best is mu N0 = {_fmt(best)}",
                 "verdict": CONFIRMED if best == 2.0 else REFUTED})
    a_b = float(np.interp(omega_b, by[2.0].omega, by[2.0].amp))
    bare_b = float(np.interp(omega_b, by[-0.2].omega, by[-0.2].amp))
    rows.append({"figure": "fig11", "claim": "Near the tuning frequency the response is reduced "
                 "significantly (absorber effect)",
                 "numbers": f"at omega_b = {_fmt(omega_b)}: A = {_fmt(a_b)} at mu N0 = 2 against "
                 f"{_fmt(bare_b)} without damper ({_fmt(bare_b / a_b, 3)} times lower)",
                 "verdict": CONFIRMED if a_b < 0.2 * bare_b else REFUTED})
    return rows


def claim_tuner_moves_more(t):
    df = t("fig12")
    parts, ok = [], True
    for md, g in df[df.sweep == "up"].groupby("md"):
        kd_total = g.kd.iloc[0] + g.kd1.iloc[0]
        omega_d = math.sqrt(kd_total / md)
        row = g.iloc[(g.omega - omega_d).abs().argmin()]
        ratio = row.amp_tuner / row.amp
        ok &= ratio > 3
        parts.append(f"Md = {_fmt(md)} (omega_d = {_fmt(omega_d)}): A_d/A = {_fmt(ratio, 3)}")
    return {"figure": "fig12", "claim": "The tuner moves with much higher amplitude than the "
            "blade, especially around the tuning frequency", "numbers": "; ".join(parts),
            "verdict": CONFIRMED if ok else REFUTED}


def claim_size(t):
    df = t("fig16")
    df = df[df.sweep == "up"]
    peaks = _peaks(df, "case")["amp"]
    order = sorted(peaks.index, key=lambda c: float(c.strip().rstrip("%")))
    values = [float(peaks[c]) for c in order]
    monotone = all(b <= a * (1 + 1e-9) for a, b in zip(values, values[1:]))
    conv = t("conventional")
    conv = conv[(conv.mu_n0 == 2.0) & (conv.c == df.c.iloc[0])]
    return {"figure": "fig16", "claim": "The damper's effect grows with the stiffness and mass "
            "(the size) of the tuner",
            "numbers": "peak blade amplitude by size: " + ", ".join(
                f"{c.strip()}: {_fmt(v)}" for c, v in zip(order, values))
            + f"; conventional damper (1 dof): {_fmt(conv.amp.max())}",
            "verdict": CONFIRMED if monotone else (PARTLY if values[-1] < values[0] else REFUTED)}


def claim_cycles(t):
    h = t("fig10")
    per = h.groupby("period").x.agg(lambda x: 0.5 * (x.max() - x.min()))
    final = per.iloc[-1]
    off = (per - final).abs() / final
    settled = int(off[off > 1e-3].index.max() + 1) if (off > 1e-3).any() else 0
    if settled >= len(per) - 1:
        return {"figure": "fig10", "claim": "Converged responses are attained after 150-200 "
                "cycles", "numbers": f"not settled within the {len(per)} cycles of the table",
                "verdict": REFUTED}
    solver = t("fig11")
    med = float(solver.periods.median())
    return {"figure": "fig10", "claim": "Converged responses are attained after 150-200 cycles",
            "numbers": f"from rest, the blade's amplitude per cycle stays within 0.1 % of its "
            f"final value after {settled} cycles; tfd-fast's shooting solver needs a median of "
            f"{_fmt(med, 3)} periods per converged point of Fig. 11 (residual 1e-8)",
            "verdict": CONFIRMED if 100 <= settled <= 300 else PARTLY}


def claims(folder):
    t = _Tables(folder)
    rows = [claim_optimum_load(t, "fig04", 0.1), claim_optimum_load(t, "fig05", 0.6),
            claim_stuck_peak(t, "fig04"), claim_stuck_peak(t, "fig05"), claim_hbm_gap(t),
            claim_no_damper(t, "fig04"), claim_no_damper(t, "fig05")]
    rows += fig11_claims(t)
    rows += [claim_tuner_moves_more(t), claim_size(t), claim_cycles(t)]
    return rows, t


def write_report(folder="results", names=None):
    """Write <folder>/REPORT.md from the tables; returns its path and the claim rows."""
    rows, t = claims(folder)
    lines = ["# The paper's claims against tfd-fast's tables", "",
             "Lee, Berger & Kim, *Feasibility study of a tunable friction damper*. Every number "
             "below is computed from the Parquet tables in this folder by `tfd report` "
             "(tfd_fast/report.py); the studies that made them are in `studies/`.", "",
             "| figure | claim of the paper | what the tables say | verdict |",
             "|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['figure']} | {r['claim']} | {r['numbers']} | **{r['verdict']}** |")
    counts = {v: sum(r["verdict"] == v for r in rows) for v in (CONFIRMED, PARTLY, REFUTED)}
    lines += ["", f"{counts[CONFIRMED]} confirmed, {counts[PARTLY]} partly, {counts[REFUTED]} "
              "refuted.", ""]
    bad = []
    for name in (names or []):
        try:
            df = t(name)
        except FileNotFoundError:
            continue
        if "status" in df:
            n = int((df.status != "ok").sum())
            if n:
                kinds = ", ".join(f"{k} {v}" for k, v in df.status[df.status != "ok"].value_counts().items())
                bad.append(f"- {name}: {n} of {len(df)} points not ok ({kinds})")
    lines += ["## Points that are not a converged steady state", ""]
    lines += bad or ["- none"]
    path = Path(folder) / "REPORT.md"
    path.write_text("\n".join(lines) + "\n")
    return path, rows
