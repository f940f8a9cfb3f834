"""Copy the recorded summary into the README: every block between ``<!-- bench:NAME -->`` and
``<!-- /bench:NAME -->`` becomes section NAME of benchmarks/results/SUMMARY.md.

    python -m benchmarks.readme
"""

import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def sections(summary):
    out = {}
    for block in re.split(r"^## ", summary, flags=re.M)[1:]:
        name, _, body = block.partition("\n")
        out[name.strip()] = body.strip()
    return out


def main():
    summary = sections((ROOT / "benchmarks" / "results" / "SUMMARY.md").read_text())
    readme = (ROOT / "README.md").read_text()

    def fill(m):
        # the summary's figures sit beside it in benchmarks/results
        body = re.sub(r"\]\((\w+\.png)\)", r"](benchmarks/results/\1)", summary[m.group(1)])
        return f"<!-- bench:{m.group(1)} -->\n{body}\n<!-- /bench:{m.group(1)} -->"

    new, count = re.subn(r"<!-- bench:(\w+) -->.*?<!-- /bench:\1 -->", fill, readme, flags=re.S)
    (ROOT / "README.md").write_text(new)
    print(f"README: {count} benchmark blocks refreshed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
