"""``python -m d2f.cli``: the ``d2f`` command."""

import sys

from d2f.cli import main

sys.exit(main())
