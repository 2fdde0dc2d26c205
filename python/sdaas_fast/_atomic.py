"""Atomic outputs: every file the package writes goes through :func:`atomic_path` (or
:func:`atomic_open` / :func:`write_text`): a temporary file in the target's folder, then
``os.replace`` on success. On any failure (disk full, a file-size limit, an exception, Ctrl-C)
the temporary file is removed and an earlier file of that name is left as it was.
Imports nothing from the package."""

from __future__ import annotations

import contextlib
import gzip
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import IO, Any

__all__ = ["atomic_open", "atomic_path", "write_bytes", "write_text"]


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Yields a temporary path beside ``path``; when the block ends normally it becomes ``path``
    (``os.replace``, with the usual ``0o666 & ~umask`` permissions), otherwise it is removed.
    The temporary name keeps the target's last suffix (``.png``, ``.csv``), for writers that
    go by the name."""
    p = Path(path)
    suffix = p.suffix if len(p.suffix) <= 16 else ""
    fd, name = tempfile.mkstemp(prefix=f".{p.name}.", suffix=f".part{suffix}", dir=p.parent)
    os.close(fd)
    tmp = Path(name)
    try:
        yield tmp
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, p)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise


@contextlib.contextmanager
def atomic_open(path: str | os.PathLike[str], mode: str = "w", *, encoding: str | None = "utf-8",
                newline: str | None = None, gzipped: bool = False) -> Iterator[IO[Any]]:
    """A file object for writing ``path`` atomically (text, or bytes with ``"wb"``); gzipped
    when ``gzipped``. The file is flushed and closed before the rename."""
    if mode not in ("w", "wb"):
        raise ValueError(f"mode: expected 'w' or 'wb', got {mode!r}")
    binary = mode == "wb"
    with atomic_path(path) as tmp:
        f: IO[Any]
        if gzipped:
            f = gzip.open(tmp, "wb") if binary else gzip.open(tmp, "wt", encoding=encoding, newline=newline)  # type: ignore[assignment]
        else:
            f = open(tmp, "wb") if binary else open(tmp, "w", encoding=encoding, newline=newline)  # noqa: SIM115
        with f:
            yield f


def write_text(path: str | os.PathLike[str], text: str, *, encoding: str = "utf-8") -> Path:
    """``Path(path).write_text(text)``, atomically."""
    with atomic_open(path, "w", encoding=encoding) as f:
        f.write(text)
    return Path(path)


def write_bytes(path: str | os.PathLike[str], data: bytes) -> Path:
    """``Path(path).write_bytes(data)``, atomically."""
    with atomic_open(path, "wb") as f:
        f.write(data)
    return Path(path)
