"""Reproduce Tamtsia et al. (2012) and measure its three claims -> reports/RESULTS.md.

The study is ``studies/reproduce_paper.py``; ``--help`` lists its options.
"""

from studies.reproduce_paper import main

if __name__ == "__main__":
    raise SystemExit(main())
