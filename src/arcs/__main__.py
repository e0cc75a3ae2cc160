"""``python -m arcs``: the same as the ``arcs`` command."""

import sys

from arcs.commands import main

sys.exit(main())
