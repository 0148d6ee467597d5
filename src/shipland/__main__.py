"""``python -m shipland``: the same as the ``shipland`` command."""

import sys

from shipland.cli import main

sys.exit(main())
