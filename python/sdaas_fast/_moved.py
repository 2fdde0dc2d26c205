"""Old module paths of sdaas_fast 0.1 raise ``ModuleNotFoundError`` naming the new path
(a meta-path finder installed by the package ``__init__``)."""

from __future__ import annotations

import sys
from collections.abc import Sequence
from importlib.machinery import ModuleSpec
from types import ModuleType

__all__ = ["MOVED", "MovedModuleFinder", "install"]

MOVED: dict[str, str] = {
    "sdaas_fast.compose": "sdaas_fast.routing",
    "sdaas_fast.select": "sdaas_fast.selection",
    "sdaas_fast.wind_synth": "sdaas_fast.wind",
    "sdaas_fast.cli_route": "sdaas_fast.cli.route",
    "sdaas_fast.baselines": "sdaas_fast.experiments.baselines",
    "sdaas_fast.reproduce": "sdaas_fast.experiments.reproduce",
    "sdaas_fast.compose_reference": "sdaas_fast.reference.routing",
    "sdaas_fast.vectorized": "sdaas_fast.reference.vectorized",
    "sdaas_fast.swarm": "sdaas_fast.energy.swarm",
    "sdaas_fast.formation": "sdaas_fast.energy.formation",
}
"""Old module path -> new module path."""


class MovedModuleFinder:
    """Finds nothing; raises ``ModuleNotFoundError`` for a moved module (and its submodules)."""

    @classmethod
    def find_spec(cls, fullname: str, path: Sequence[str] | None = None,
                  target: ModuleType | None = None) -> ModuleSpec | None:
        for old, new in MOVED.items():
            if fullname == old or fullname.startswith(old + "."):
                raise ModuleNotFoundError(
                    f"No module named {fullname!r}: sdaas_fast 0.2 moved it to {new!r} (import {new} instead)",
                    name=fullname)
        return None


def install() -> None:
    """Puts the finder first on ``sys.meta_path`` (once)."""
    if not any(f is MovedModuleFinder for f in sys.meta_path):
        sys.meta_path.insert(0, MovedModuleFinder)
