"""matplotlib helpers of the experiments (the ``plot`` extra): a headless pyplot."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from .._atomic import atomic_path

__all__ = ["pyplot", "savefig"]


def pyplot() -> Any:
    """``matplotlib.pyplot`` on the Agg backend; an ImportError with the install hint if missing."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        raise ImportError("sdaas reproduce draws its figures with matplotlib: pip install 'sdaas-fast[plot]'") from None
    return plt


def savefig(fig: Any, path: str | os.PathLike[str], **kwargs: Any) -> Path:
    """``fig.savefig(path, **kwargs)``, atomically (a temporary file beside ``path``, then a
    rename); the format comes from the name (default PNG)."""
    p = Path(path)
    fmt = kwargs.pop("format", None) or (p.suffix[1:].lower() or "png")
    with atomic_path(p) as tmp:
        fig.savefig(tmp, format=fmt, **kwargs)
    return p
