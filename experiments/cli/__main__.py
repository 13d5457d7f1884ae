"""``python -m experiments.cli ARGS``: the ``fwmg`` command line."""

import sys

from experiments.cli.entry_point import main

sys.exit(main())
