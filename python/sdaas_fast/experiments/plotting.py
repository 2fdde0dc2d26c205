"""matplotlib helpers of the experiments (the ``plot`` extra): a headless pyplot."""

from __future__ import annotations

from typing import Any

__all__ = ["pyplot"]


def pyplot() -> Any:
    """``matplotlib.pyplot`` on the Agg backend; an ImportError with the install hint if missing."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        raise ImportError("sdaas reproduce draws its figures with matplotlib: pip install 'sdaas-fast[plot]'") from None
    return plt
