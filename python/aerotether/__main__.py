"""``python -m aerotether``: the command line of :mod:`aerotether.faces.cli`."""

import sys

from aerotether.faces.cli.app import main

if __name__ == "__main__":
    sys.exit(main())
