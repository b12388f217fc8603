"""Do the arm's paths stay within the bound its measurement allows? Start by start.

The study is ``studies/path_bound.py``; ``--help`` lists its options.
"""

from studies.path_bound import main

if __name__ == "__main__":
    raise SystemExit(main())
