"""``python -m aptrack``: see :mod:`aptrack.cli`."""

import sys

from .cli import main

sys.exit(main())
