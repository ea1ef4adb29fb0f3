"""``python -m patterngen``: the same as the ``patterngen`` console script."""

import sys

from .cli import main

sys.exit(main())
