"""``python -m arcs``: the same as the ``arcs`` command."""

import sys

from arcs.cli import main

sys.exit(main())
