"""``python -m intercalate.io ...`` (the ``intercalate export`` command)."""

import sys

from . import main

sys.exit(main())
