"""``python -m pipesim``: the ``pipesim`` command."""

import sys

from pipesim.cli import main

sys.exit(main())
