"""Measure the remedies for legendre's false equilibria -> reports/false-equilibria.md's tables.

The study is ``studies/remedies_report.py``; ``--help`` lists its options.
"""

from studies.remedies_report import main

if __name__ == "__main__":
    raise SystemExit(main())
