"""Accuracy, continuity and cost of dense moments measured in rendered MuJoCo frames.

The study is ``studies/dense_accuracy.py``; ``--help`` lists its options.
"""

from studies.dense_accuracy import main

if __name__ == "__main__":
    raise SystemExit(main())
