"""The "Convergence domain" section of reports/RESULTS.md: basins of attraction per feature set.

The study is ``studies/basin_report.py``; ``--help`` lists its options.
"""

from studies.basin_report import main

if __name__ == "__main__":
    raise SystemExit(main())
