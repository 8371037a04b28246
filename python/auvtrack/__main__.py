"""``python -m auvtrack``: the same as the ``auvtrack`` command."""

import sys

from .cli import main

sys.exit(main())
