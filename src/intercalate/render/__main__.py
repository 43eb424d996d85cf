"""``python -m intercalate.render ...``: the ``intercalate render`` command (the Makefile runs
``python -m intercalate.render --check``). An entry point, like ``intercalate.cli:main``."""

from __future__ import annotations

import sys

from ..cli.render import main

if __name__ == "__main__":  # importing it (the docs build does) runs nothing
    sys.exit(main())
