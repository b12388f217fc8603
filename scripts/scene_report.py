"""The "Textured scenes" section of reports/RESULTS.md: every set at its operating point.

The study is ``studies/scene_report.py``; ``--help`` lists its options.
"""

from studies.scene_report import main

if __name__ == "__main__":
    raise SystemExit(main())
