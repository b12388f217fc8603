"""Do the two simulators agree? The arm and the free-flying camera from the same starts.

The study is ``studies/sweep_agreement.py``; ``--help`` lists its options.
"""

from studies.sweep_agreement import main

if __name__ == "__main__":
    raise SystemExit(main())
