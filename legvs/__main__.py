"""``python -m legvs``: the command line."""

import sys

from legvs.cli.main import main

sys.exit(main())
