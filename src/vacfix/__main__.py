"""``python -m vacfix``."""

import sys

from vacfix.cli.main import main

sys.exit(main())
