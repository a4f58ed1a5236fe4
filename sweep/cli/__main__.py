"""``python -m sweep.cli``: the ``sweep`` command."""

import sys

from .commands import main

sys.exit(main())
