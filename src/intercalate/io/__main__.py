"""``python -m intercalate.io ...`` (the ``intercalate export`` command)."""

import sys

from . import main

if __name__ == "__main__":  # importing it (the docs build does) runs nothing
    sys.exit(main())
