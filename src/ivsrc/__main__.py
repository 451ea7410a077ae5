"""``python -m ivsrc`` is the ``ivsrc`` command."""

import sys

from .cli import main

sys.exit(main())
