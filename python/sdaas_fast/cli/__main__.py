"""``python -m sdaas_fast.cli``: the ``sdaas`` command."""

from __future__ import annotations

import sys

from .parser import main

if __name__ == "__main__":
    sys.exit(main())
