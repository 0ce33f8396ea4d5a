"""`python -m app.cli`: the dualhoist command."""

import sys

from app.cli import main

sys.exit(main())
