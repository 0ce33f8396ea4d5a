"""`python -m app.cli`: the dualhoist command."""

import sys

from app.cli import main

if __name__ == "__main__":  # worker processes import this module too: they must not run it
    sys.exit(main())
