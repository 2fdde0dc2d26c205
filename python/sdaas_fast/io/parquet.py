"""Parquet output of a service table (needs pyarrow: ``pip install 'sdaas-fast[io]'``)."""

from __future__ import annotations

import os
from collections.abc import Mapping

import numpy as np

from .._atomic import atomic_path
from ..errors import InputError

__all__ = ["write_parquet"]


def write_parquet(path: str | os.PathLike[str], cols: Mapping[str, np.ndarray]) -> None:
    """Writes columns to Parquet (needs pyarrow: ``pip install 'sdaas-fast[io]'``), atomically."""
    try:
        import pyarrow as pa  # type: ignore[import-untyped, unused-ignore]
        import pyarrow.parquet as pq  # type: ignore[import-untyped, unused-ignore]
    except ImportError:
        raise InputError("Parquet output needs pyarrow, which is not installed: pip install 'sdaas-fast[io]' "
                         "(or pip install pyarrow), or write .csv / .graphml", arg="format") from None
    arrays = {}
    for k, a in cols.items():
        arr = np.asarray(a)
        arrays[k] = pa.array(arr.tolist()) if arr.dtype == object else pa.array(arr)
    table = pa.table(arrays)
    with atomic_path(path) as tmp:
        pq.write_table(table, str(tmp))
