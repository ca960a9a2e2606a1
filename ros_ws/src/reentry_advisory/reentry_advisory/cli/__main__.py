"""``python -m reentry_advisory.cli``: the `reentry-advisory` command."""

import sys

from reentry_advisory.cli import main

sys.exit(main())
