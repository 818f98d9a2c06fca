"""``python -m coopik``: the ``coopik`` command."""

import sys

from .cli import main

sys.exit(main())
