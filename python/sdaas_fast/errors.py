"""Errors of sdaas_fast: one family for all bad input."""
from __future__ import annotations
class InputError(ValueError):
    """Bad input: ``arg`` names the argument, ``index`` the first offending element where there is one."""
    def __init__(self, message: str, *, arg: str | None = None, index: int | None = None) -> None:
        super().__init__(message)
        self.arg = arg
        self.index = index
