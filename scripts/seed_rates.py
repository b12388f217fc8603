"""Convergence rates that hold on any seed: the free-flying camera on every shipped scenario.

The study is ``studies/seed_rates.py``; ``--help`` lists its options.
"""

from studies.seed_rates import main

if __name__ == "__main__":
    raise SystemExit(main())
