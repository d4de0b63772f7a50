"""``python -m cosim``: see :mod:`cosim.cli`."""

import sys

from .cli import main

# The guard: Dask's worker processes are spawned and import the main module again.
if __name__ == "__main__":
    sys.exit(main())
