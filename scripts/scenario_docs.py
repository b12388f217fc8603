"""Regenerate the key reference table of docs/scenarios.md from legvs.scenario.spec.

python scripts/scenario_docs.py          # rewrite the table
python scripts/scenario_docs.py --check  # exit 1 if the doc is out of date
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from legvs.scenario.spec import schema_markdown

DOC = Path(__file__).resolve().parents[1] / "docs" / "scenarios.md"
START, END = "<!-- schema:start -->\n", "<!-- schema:end -->"


def render(text: str) -> str:
    head, rest = text.split(START, 1)
    _, tail = rest.split(END, 1)
    return head + START + schema_markdown() + END + tail


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--check", action="store_true")
    args = ap.parse_args()
    text = DOC.read_text()
    new = render(text)
    if args.check:
        return 0 if new == text else 1
    DOC.write_text(new)
    return 0


if __name__ == "__main__":
    sys.exit(main())
