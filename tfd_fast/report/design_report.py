"""``results/DESIGN.md``: the paper's open design questions answered by located peaks and
optimisation (tfd.peak, tfd.optimize) instead of grids. Every number comes from the design
studies' summaries (<out>/<study>.json, written by design_study.run_design) and, for the
paper's own grid readings, from the paper's tables; nothing is typed in."""

from __future__ import annotations

import json
import time
from pathlib import Path

import pandas as pd

from tfd_fast.run.design import format_params, run_design, summary

# run by make paper after the paper's studies (see paper.py), in this order
DESIGN_STUDIES = ("design_load", "design_split", "design_size")


def markdown(study, data):
    """The summary as markdown."""
    lines = [f"# {study.name}", ""]
    if study.description:
        lines += [study.description, ""]
    how = f"{study.method}" + (f", {study.harmonics} harmonic(s)" if study.method == "hbm" else "")
    lines += [
        f"Model {study.model}, {how}; the highest peak in omega = {study.omega[0]:g} .. "
        f"{study.omega[1]:g} minimised over "
        + (", ".join(f"{k} in [{lo:g}, {hi:g}]" for k, (lo, hi) in study.vary.items()) or "(chart only)")
        + ".",
        "",
    ]
    if study.robust is not None:
        r = study.robust
        lines += [
            "Robust design: "
            + ", ".join(f"{k} {d} +-{100 * s:g} %" for k, (d, s) in r.spread.items())
            + f"; statistic {r.statistic} over "
            + ("the ends of the spread" if r.sampler == "corners" else f"{r.sampler} samples (seed {r.seed})")
            + " and the nominal point.",
            "",
        ]
    if study.vary:
        head = "| run | optimum | peak (nominal) | at omega |"
        sep = "|---|---|---|---|"
        if study.robust is not None:
            head += f" {study.robust.statistic} under scatter | nominal optimum | its peak | its {study.robust.statistic} under scatter | robust costs at nominal | robust saves under scatter |"
            sep += "---|---|---|---|---|---|"
        lines += [head, sep]
        for e in data["runs"]:
            o = e.get("optimum")
            if o is None:
                continue
            row = (
                f"| {e['run']} | {format_params(o['params'])} | {o['peak_amp']:.6g} | {o['peak_omega']:.6g} |"
            )
            if "nominal_optimum" in e:
                n = e["nominal_optimum"]
                row += (
                    f" {o['cost']:.6g} | {format_params(n['params'])} | {n['peak_amp']:.6g} | "
                    f"{e['nominal_under_scatter']:.6g} | {e['cost_at_nominal']:+.4g} | "
                    f"{e['saving_under_scatter']:+.4g} |"
                )
            lines.append(row)
        lines.append("")
    if study.chart:
        key = study.chart[0]
        lines += [
            f"Design chart: the highest peak against {key} "
            f"({len(study.chart[1])} values, {min(study.chart[1]):g} .. "
            f"{max(study.chart[1]):g}); the lowest per run:",
            "",
        ]
        for e in data["runs"]:
            if "chart_best" in e:
                b = e["chart_best"]
                lines.append(f"- {e['run']}: {b['peak_amp']:.6g} at {key} = {b[key]:.6g}")
        lines.append("")
    return "\n".join(lines) + "\n"


def write_design(study, results, out):
    """``<out>/<study>.md`` and the figures of a design study's results; the files written."""
    from tfd_fast.report.design_plots import plot_design

    out = Path(out)
    (out / f"{study.name}.md").write_text(markdown(study, summary(study, results)))
    return [out / f"{study.name}.md"] + plot_design(study, results, out / "figures")


def run_design_study(study, out="results", **run):
    """Run a design study (run.design.run_design: tables and JSON summary) and write its
    markdown and figures; the list of DesignRun."""
    results = run_design(study, out, **run)
    write_design(study, results, out)
    return results


def _made_by(study, out):
    """Whether <out>/<study>.parquet and .json were made by this study's text and this code
    (the table's fingerprint, tfd_fast.run.design.metadata): then they are reused."""
    from tfd_fast.run.design import metadata
    from tfd_fast.run.table import table_metadata

    table, summary = Path(out) / f"{study.name}.parquet", Path(out) / f"{study.name}.json"
    if not (table.exists() and summary.exists()):
        return False
    want = json.loads(metadata(study)["tfd_fast"])["fingerprint"]
    return table_metadata(table).get("fingerprint") == want


def run_design_studies(
    studies="studies", out="results", jobs=None, names=DESIGN_STUDIES, log=print, fresh=False
):
    """Run the design studies into ``out``; {study: seconds}. A study whose tables there were
    made by the same text and code is reused (as tfd run resumes), unless ``fresh``."""
    from tfd_fast.studies.design import load

    timings = {}
    for name in names:
        t0 = time.perf_counter()
        study = load(Path(studies) / f"{name}.yaml")
        if not fresh and _made_by(study, out):
            timings[name] = 0.0
            log(f"{name:<13} reused: its tables in {out} were made by this study and this code")
            continue
        runs = run_design_study(study, out, jobs=jobs or 1)
        timings[name] = time.perf_counter() - t0
        log(
            f"{name:<13} {len(runs):>6} runs, {sum(r.optimum.n_evaluations for r in runs if r.optimum):>5} "
            f"evaluations, {timings[name]:6.1f} s"
        )
    return timings


def _load(out, name):
    path = Path(out) / f"{name}.json"
    if not path.exists():
        raise FileNotFoundError(f"{path}: missing; run `tfd optimize studies/{name}.yaml`")
    return json.loads(path.read_text())


def _nominal(e):
    """The nominal optimum of a run (a robust run keeps it beside the robust one)."""
    return e.get("nominal_optimum", e["optimum"])


def _g(x, d=4):
    return f"{x:.{d}g}"


def _params(p):
    return ", ".join(f"{k} = {_g(v)}" for k, v in p.items())


def _grid_reading(out, table):
    """The paper's way: the lowest grid maximum over mu_n0 > 0 of a figure's table."""
    path = Path(out) / f"{table}.parquet"
    if not path.exists():
        return None
    df = pd.read_parquet(path)
    df = df[(df.mu_n0 > 0) & (df.status == "ok")]
    peaks = df.groupby("mu_n0")["amp"].max()
    return float(peaks.idxmin()), float(peaks.min()), peaks


def _scatter_row(e):
    o, n = e["optimum"], e["nominal_optimum"]
    return (
        f"| {e['run']} | {_params(n['params'])} | {_g(n['peak_amp'])} | "
        f"{_g(e['nominal_under_scatter'])} | {_params(o['params'])} | {_g(o['peak_amp'])} | "
        f"{_g(o['cost'])} | {_g(e['cost_at_nominal'], 3)} | {_g(e['saving_under_scatter'], 3)} |"
    )


SCATTER_HEAD = [
    "| run | nominal optimum | its peak | its worst case under scatter | robust optimum "
    "| its peak (nominal) | its worst case | robust costs at nominal | robust saves "
    "under scatter |",
    "|---|---|---|---|---|---|---|---|---|",
]


def _load_section(out, d):
    lines = [
        "## 1. The best normal load of the conventional damper (Figs. 4 and 5)",
        "",
        f"One-term HBM (the paper's method), the highest resonance peak of the blade in "
        f"omega = {d['band'][0]:g} .. {d['band'][1]:g} located to 1e-6 and minimised over "
        f"mu N0 in {d['vary']['mu_n0']} (coarse grid, then Brent's method).",
        "",
        "| figure | mu gamma | best mu N0 | located peak | at omega | the paper's 0.01 grid: "
        "lowest peak over its loads |",
        "|---|---|---|---|---|---|",
    ]
    for e, fig in zip(d["runs"], ("fig04", "fig05")):
        o = _nominal(e)
        grid = _grid_reading(out, fig)
        reading = f"{_g(grid[1])} at mu N0 = {_g(grid[0])}" if grid else "(table missing)"
        lines.append(
            f"| {fig} | {_g(e['params']['mu_gamma'])} | {_g(o['params']['mu_n0'], 5)} "
            f"| {_g(o['peak_amp'], 6)} | {_g(o['peak_omega'], 6)} | {reading} |"
        )
    where = []
    for e in d["runs"]:
        mu = _nominal(e)["params"]["mu_n0"]
        side = "between 1 and 2" if 1 <= mu <= 2 else ("below 1" if mu < 1 else "above 2")
        where.append(f"{side} for mu gamma = {_g(e['params']['mu_gamma'])}")
    lines += [
        "",
        'The paper reads "the peak decreases until mu N0 = 1, then increases beyond '
        '2" off five loads; the located optimum lies '
        + " and ".join(where)
        + " (the damper performance curve: `figures/design_load_chart.png`).",
        "",
    ]
    return lines


def _split_section(d, out):
    e = d["runs"][0]
    o = _nominal(e)
    share = o["params"]["kd_split"]
    total = e["params"]["kd1"] + e["params"]["kd"]
    lo, hi = d["vary"]["kd_split"]
    at_bound = abs(share - lo) <= 0.01 * (hi - lo)  # on or next to it
    peaks = ", ".join(f"{_g(p['amp'], 5)} at omega = {_g(p['omega'], 5)}" for p in o["peaks"])
    lines = [
        "## 2. The tunable damper at Kd1 + Kd2 = 0.1: split and normal load",
        "",
        f"One-term HBM of the Fig. 11 system (C = {_g(e['params']['c'])}), the tuner kept "
        f"on omega_b (Md = {_g(e['params']['md'])}); the higher of the two peaks in omega = "
        f"{d['band'][0]:g} .. {d['band'][1]:g} minimised over mu N0 in "
        f"{d['vary']['mu_n0']} and Kd1's share in {d['vary']['kd_split']} (a 5 x 5 grid, "
        "then Nelder-Mead).",
        "",
        f"- best: mu N0 = {_g(o['params']['mu_n0'], 5)}, Kd1 = {_g(share * total, 4)}, "
        f"Kd2 = {_g((1 - share) * total, 4)} (Kd1 : Kd2 = 1 : {_g((1 - share) / share, 3)}); "
        f"peaks {peaks}; {o['evaluations']} evaluations.",
    ]
    if at_bound:
        lines.append(
            f"- the best share lies at its lower bound {lo:g} (within 1 % of the range): the smaller the tuner's "
            "spring to ground, the lower the peaks (with Kd1 = 0 the tuner has no "
            "spring at all and drifts, DESIGN section 2, so a bound is needed)."
        )
    path = Path(out) / "design_split_chart.parquet"
    if path.exists():
        ch = pd.read_parquet(path).sort_values("mu_n0")
        at = "; ".join(
            f"mu N0 = {_g(r.mu_n0)}: {_g(r.peak_amp, 5)}"
            if r.status == "ok"
            else f"mu N0 = {_g(r.mu_n0)}: {r.status}"
            for r in ch.itertuples()
        )
        lines.append(
            f"- the paper's split (Kd1 = {_g(e['params']['kd1'])}, Kd2 = "
            f"{_g(e['params']['kd'])}), located peaks: {at}."
        )
    return lines + [""]


def _size_section(d, out):
    lines = [
        "## 3. The tuner's size (Fig. 16): peak against tuner mass",
        "",
        f"One-term HBM, Kd = Kd1 + Kd2 from 1 % to 31 % of K (split 1 : 9), the tuner on "
        f"omega_b; per size the normal load that minimises the higher peak in omega = "
        f"{d['band'][0]:g} .. {d['band'][1]:g}, beside the paper's mu N0 = 2.",
        "",
        "| size | Md | best mu N0 | peak at the best load | peak at mu N0 = 2 | gain per % |",
        "|---|---|---|---|---|---|",
    ]
    chart = pd.read_parquet(Path(out) / "design_size_chart.parquet")
    prev, best, gains, loads = None, [], [], []
    for e in d["runs"]:
        o = _nominal(e)
        md = e["params"]["md"]
        c = chart[(chart.run == e["run"]) & (chart.mu_n0 == 2.0) & (chart.status == "ok")]
        at2 = _g(float(c.peak_amp.iloc[0]), 5) if len(c) else "n/a"
        size = float(e["run"].strip(" %"))
        if prev is not None:
            gains.append((prev[1] - o["peak_amp"]) / (size - prev[0]))
        gain = _g(gains[-1], 3) if prev is not None else ""
        prev = (size, o["peak_amp"])
        best.append(o["peak_amp"])
        loads.append(o["params"]["mu_n0"])
        lines.append(
            f"| {e['run']} | {_g(md)} | {_g(o['params']['mu_n0'], 4)} | "
            f"{_g(o['peak_amp'], 5)} | {at2} | {gain} |"
        )
    falls = all(b > a for a, b in zip(best[1:], best[:-1]))
    shrinks = all(b > a for a, b in zip(gains[1:], gains[:-1]))
    lines += [
        "",
        f"The best peak {'falls' if falls else 'does not fall'} with the tuner's size at "
        f"every step, {'by less per % the larger the tuner' if shrinks else 'not always by less per %'}"
        f" ({_g(best[0])} at {d['runs'][0]['run'].strip()} to {_g(best[-1])} at "
        f"{d['runs'][-1]['run'].strip()}): the trade-off of Fig. 16, a heavier tuner for a "
        f"lower peak{', with diminishing returns' if falls and shrinks else ''}. The best "
        f"load lies between mu N0 = {_g(min(loads), 3)} and {_g(max(loads), 3)} at every "
        "size (the paper's studies use 2).",
        "",
    ]
    return lines


def _scatter_section(datas):
    lines = [
        "## 4. The same under a +-20 % friction scatter",
        "",
        "The friction coefficient scatters by +-20 % (mu N0 and mu gamma together, uniform); "
        "the robust design minimises the worst case over the spread (its ends and the "
        "nominal point: the peak is V-shaped in the load, so the worst case lies at an "
        "end). Beside it, the nominal optimum and its worst case.",
        "",
    ] + SCATTER_HEAD
    for d in datas:
        for e in d["runs"]:
            if "nominal_optimum" in e:
                lines.append(_scatter_row({**e, "run": f"{d['study']}: {e['run']}"}))
    return lines + [""]


def write_design_report(out="results", timings=None):
    """Write <out>/DESIGN.md from the design studies' summaries; returns its path."""
    datas = [_load(out, name) for name in DESIGN_STUDIES]
    lines = [
        "# The paper's design questions, answered",
        "",
        "Made by `make paper` from "
        + ", ".join(f"`studies/{n}.yaml`" for n in DESIGN_STUDIES)
        + " (`tfd optimize`): every peak "
        "located on the response curve (tfd.peak, 1e-6 in amplitude and frequency), every "
        "optimum found by tfd.optimize; every evaluation is in "
        "`<study>.parquet`, the summaries in `<study>.json` and `<study>.md`.",
        "",
    ]
    lines += _load_section(out, datas[0])
    lines += _split_section(datas[1], out)
    lines += _size_section(datas[2], out)
    lines += _scatter_section(datas)
    if timings:
        lines += ["Cost: " + ", ".join(f"{k} {v:.1f} s" for k, v in timings.items()) + ".", ""]
    path = Path(out) / "DESIGN.md"
    path.write_text("\n".join(lines))
    return path
