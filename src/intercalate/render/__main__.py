"""``python -m intercalate.render ...`` (the ``intercalate render`` command)."""

import sys

from . import main

sys.exit(main())
