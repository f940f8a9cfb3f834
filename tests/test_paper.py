"""The paper end to end on reduced studies (coarse omega): YAML -> runner -> Parquet -> figures
-> claims report, the same path as `make paper`."""
import re
from pathlib import Path

import pandas as pd

from tfd_fast import paper
from tfd_fast.report import CONFIRMED, PARTLY, REFUTED


def coarse(text):
    text = re.sub(r"step: 0\.00(25|5)", "step: 0.04", text)
    text = text.replace("step: 0.01}", "step: 0.03}")
    return text.replace("periods: 200", "periods: 80")


def test_paper_end_to_end_on_coarse_studies(tmp_path):
    studies = tmp_path / "studies"
    studies.mkdir()
    for name in paper.PAPER_STUDIES:
        src = (Path(__file__).resolve().parents[1] / "studies" / f"{name}.yaml").read_text()
        (studies / f"{name}.yaml").write_text(coarse(src))
    out = tmp_path / "results"
    lines = []
    timings, rows = paper.run_paper(studies, out, jobs=1, log=lines.append)
    assert len(lines) == len(paper.PAPER_STUDIES) + 1
    for name in paper.PAPER_STUDIES:
        assert len(pd.read_parquet(out / f"{name}.parquet")) > 0
        for ext in ("png", "svg"):
            assert (out / "figures" / f"{name}.{ext}").stat().st_size > 5000
    report = (out / "REPORT.md").read_text()
    assert len(rows) >= 12
    for r in rows:
        assert r["verdict"] in (CONFIRMED, PARTLY, REFUTED)
        assert r["numbers"] and r["numbers"] in report
    # the claims that hold on any grid: the stuck absorber and the tuner's large motion
    def verdict(start):
        return next(r["verdict"] for r in rows if r["claim"].startswith(start))
    assert verdict("mu N0 = 5 and 10 are almost identical") == CONFIRMED
    assert verdict("The tuner moves with much higher amplitude") == CONFIRMED
