"""``python -m gridfold.cli``: the ``gridfold`` command."""

import sys

from . import main

sys.exit(main())
