"""``python -m vacfix``."""

import sys

from vacfix.cli import main

sys.exit(main())
