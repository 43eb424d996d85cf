"""``python -m intercalate.cli ...`` (the ``intercalate`` command)."""

import sys

from . import main

sys.exit(main())
