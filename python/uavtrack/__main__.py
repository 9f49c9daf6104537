"""``python -m uavtrack``: the command-line interface."""

import sys

from uavtrack.cli import main

sys.exit(main())
