"""``python -m rss6opt`` is the ``rss6opt`` command."""

import sys

from .cli import main

sys.exit(main())
