"""Regenerate the key reference table of docs/scenarios.md from the scenario schema.

The study is ``studies/scenario_docs.py``; ``--help`` lists its options.
"""

from studies.scenario_docs import main

if __name__ == "__main__":
    raise SystemExit(main())
