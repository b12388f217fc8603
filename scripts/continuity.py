"""How continuously a rendered run measures its features: each feature's largest step
along the path against the median of its ten neighbouring steps, on the arm and on the
free-flying camera from the same start.

The study is ``studies/continuity.py``; ``--help`` lists its options.
"""

from studies.continuity import main

if __name__ == "__main__":
    raise SystemExit(main())
