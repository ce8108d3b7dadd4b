"""``python -m scripts.cli`` is the ``relopush`` command."""

import sys

from scripts.cli import main

sys.exit(main())
