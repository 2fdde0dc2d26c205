"""The error family of sdaas_fast: :class:`InputError` for every bad input, and
:class:`SkywayWarning` for input changed on the way in. Imports nothing from the package."""

from __future__ import annotations

import sys
import warnings
from pathlib import Path
from typing import Any

__all__ = ["InputError", "SkywayWarning", "warn"]


class InputError(ValueError):
    """Bad input. ``arg`` names the argument (or None), ``index`` the first offending index
    (or None). The message says what is wrong and, where there is one, the index."""

    arg: str | None
    index: int | None

    def __init__(self, message: str, *, arg: str | None = None, index: int | None = None) -> None:
        super().__init__(message)
        self.arg = arg
        self.index = None if index is None else int(index)

    def __reduce__(self) -> tuple[Any, ...]:
        return (_rebuild, (type(self), str(self), self.arg, self.index))


def _rebuild(cls: type[InputError], message: str, arg: str | None, index: int | None) -> InputError:
    return cls(message, arg=arg, index=index)


class SkywayWarning(UserWarning):
    """Input was changed on the way in (items dropped or merged) or is unusual (disconnected,
    zero-length segments). The message says how many and which."""


_PKG_DIR = Path(__file__).resolve().parent


def _inside_package(filename: str) -> bool:
    try:
        return Path(filename).resolve().is_relative_to(_PKG_DIR)
    except (OSError, ValueError):  # pragma: no cover - odd frames such as <string>
        return False


def warn(message: str, category: type[Warning] = SkywayWarning) -> None:
    """Warns, attributing the warning to the first caller outside this package."""
    level = 2
    frame = sys._getframe(1)
    while frame is not None and _inside_package(frame.f_code.co_filename):
        frame = frame.f_back  # type: ignore[assignment]
        level += 1
    warnings.warn(message, category, stacklevel=level)
