"""Regenerate the key reference table of docs/scenarios.md from the scenario schema.

python scripts/scenario_docs.py          # rewrite the table
python scripts/scenario_docs.py --check  # exit 1 if the doc is out of date
"""

from __future__ import annotations

import argparse
from pathlib import Path

from legvs import scenario_schema_markdown

DOC = Path(__file__).resolve().parents[1] / "docs" / "scenarios.md"
START, END = "<!-- schema:start -->\n", "<!-- schema:end -->"


def render(text: str) -> str:
    """``text`` (docs/scenarios.md) with the table between its markers regenerated."""
    head, rest = text.split(START, 1)
    _, tail = rest.split(END, 1)
    return head + START + scenario_schema_markdown() + END + tail


def is_current(doc: Path = DOC) -> bool:
    """Whether ``doc`` holds the table the schema gives today."""
    text = doc.read_text()
    return render(text) == text


def main(argv: list[str] | None = None) -> int:
    """``python scripts/scenario_docs.py [--check]``."""
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--check", action="store_true")
    args = ap.parse_args(argv)
    text = DOC.read_text()
    new = render(text)
    if args.check:
        return 0 if new == text else 1
    DOC.write_text(new)
    return 0
