"""``python -m intercalate.cli ...`` (the ``intercalate`` command)."""

from __future__ import annotations

import sys

from . import main

if __name__ == "__main__":  # importing it (the docs build does) runs nothing
    sys.exit(main())
