"""``python -m dem_simplifier.core.cli``: the command line, as the ``dem-simplifier`` entry point runs it."""

import sys

from . import main

# The guard keeps the spawned workers of a tiled run, which import this module, from running it.
if __name__ == "__main__":
    sys.exit(main())
