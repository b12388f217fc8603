"""The accuracy limit of each shipped scenario: what the measurement floor and the weakest
direction of L* allow, against what the run reaches.

The study is ``studies/accuracy_limits.py``; ``--help`` lists its options.
"""

from studies.accuracy_limits import main

if __name__ == "__main__":
    raise SystemExit(main())
