"""``python -m legvs``: the command line."""

import sys

from legvs.cli import main

sys.exit(main())
