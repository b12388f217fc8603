"""Regenerate reports/core-results.md: L* at the desired pose and the convergence table.

The study is ``studies/core_report.py``; ``--help`` lists its options.
"""

from studies.core_report import main

if __name__ == "__main__":
    raise SystemExit(main())
