"""The result of a selection: :class:`SelectionResult` (per-service arrays), :class:`PartialSelection`
(only the outputs asked for) and :class:`Reason`."""

from __future__ import annotations

import enum
from dataclasses import dataclass, field, fields
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    from .._types import OutputName
    from ..energy.model import Assignment, Mode, Objective
    from ..wind.scaling import Scaling

__all__ = ["OUTPUTS", "REASON_LABELS", "PartialSelection", "Reason", "SelectionResult"]

OUTPUTS: tuple[OutputName, ...] = ("selected", "formation", "energy_j", "reason", "worst_fraction", "min_reserve_j")
"""The per-service outputs of a selection, in this order (``select(..., outputs=...)``)."""


class Reason(enum.IntEnum):
    """Why a service was or was not selected (``SelectionResult.reason`` holds these codes)."""

    OK = 0
    BATTERY = 1
    UNSAFE_WIND = 2

    @property
    def label(self) -> str:
        return ("ok", "battery", "unsafe wind")[self.value]


REASON_LABELS = tuple(r.label for r in Reason)


@dataclass(frozen=True, eq=False)
class SelectionResult:
    """Per-service results, as numpy arrays of one entry per input service.

    Attributes:
        selected: bool, the service is kept (every drone can fly it, wind is safe).
        formation: int8 code into ``formations``; -1 where the wind is unsafe.
        energy_j: swarm energy in the chosen formation (J); NaN where the wind is unsafe.
        reason: uint8 :class:`Reason` code: 0 ok, 1 battery, 2 unsafe wind.
        worst_fraction: the worst drone's energy as a fraction of what it may spend,
            ``max_i E_i / ((b_i - r_i) C)``; the service is feasible iff <= 1. With full
            batteries and no reserve this is the fraction of battery used. NaN if unsafe.
        min_reserve_j: the worst drone's energy left above its reserve after the flight (J).
        drone_energy_j: (services, drones) per-drone energy (J), when asked for.
        assignment_rule: ``"fixed"`` (drone i flies position i, the paper) or ``"best"``.
        assignment: with ``assignment_rule="best"``, (services, drones) int8: the formation
            position each drone flies on the service (a permutation per row); rows of -1 where
            the wind is unsafe (not evaluated). None with ``"fixed"`` (the identity).
        fixed_formation, fixed_wind_speed, fixed_wind_dir, fixed_length_m: for Fixed, the formation
            chosen and the averaged wind (mean speed m/s, modal direction code) and mean length
            (m) it was chosen from, over the services with safe wind; None for Adaptive. The
            name forms: ``fixed_formation_name``, ``fixed_wind_dir_name``.
    """

    selected: np.ndarray
    formation: np.ndarray
    energy_j: np.ndarray
    reason: np.ndarray
    worst_fraction: np.ndarray
    min_reserve_j: np.ndarray
    mode: Mode
    objective: Objective
    wind_scaling: Scaling
    formations: tuple[str, ...]
    directions: tuple[str, ...]
    drone_energy_j: np.ndarray | None = None
    assignment_rule: Assignment = "fixed"
    assignment: np.ndarray | None = None
    fixed_formation: int | None = None
    fixed_wind_speed: float | None = None
    fixed_wind_dir: int | None = None
    fixed_length_m: float | None = field(default=None, repr=False)

    def __len__(self) -> int:
        return int(self.selected.shape[0])

    def __reduce__(self) -> tuple[Any, ...]:
        """Pickles as its arrays and fields."""
        return (_restore, ({f.name: getattr(self, f.name) for f in fields(self)},))

    @property
    def n_selected(self) -> int:
        """Number of selected services."""
        return int(np.count_nonzero(self.selected))

    @property
    def formation_names(self) -> np.ndarray:
        """Formation name per service ('' where the wind is unsafe)."""
        names = np.array([*self.formations, ""], dtype=object)
        return names[np.where(self.formation >= 0, self.formation, len(self.formations))]

    @property
    def reason_labels(self) -> np.ndarray:
        """Reason per service as text: 'ok', 'battery' or 'unsafe wind'."""
        out: np.ndarray = np.array(REASON_LABELS, dtype=object)[self.reason]
        return out

    @property
    def fixed_formation_name(self) -> str | None:
        """Name of the formation Fixed chose, or None."""
        f = self.fixed_formation
        return None if f is None or f < 0 else self.formations[f]

    @property
    def fixed_wind_dir_name(self) -> str | None:
        """Name of the modal wind direction Fixed chose from (``front``, ``right``, ``left``),
        or None for Adaptive."""
        d = self.fixed_wind_dir
        return None if d is None or d < 0 else self.directions[d]

    def counts(self) -> dict[str, int]:
        """How many services were kept and why the others were left out."""
        c = np.bincount(self.reason, minlength=3)
        return {"selected": self.n_selected, "battery": int(c[1]), "unsafe wind": int(c[2]), "total": len(self)}

    def total_energy_j(self) -> float:
        """Sum of swarm energy over the selected services (J)."""
        return float(self.energy_j[self.selected].sum())

    def __repr__(self) -> str:
        extra = "" if self.assignment_rule == "fixed" else f", assignment={self.assignment_rule!r}"
        if self.mode == "fixed":
            extra += f", fixed_formation={self.fixed_formation_name!r}"
        return f"SelectionResult(mode={self.mode!r}, objective={self.objective!r}, {self.counts()}{extra})"


def _restore(values: dict[str, Any]) -> SelectionResult:
    """Unpickles a :class:`SelectionResult`."""
    return SelectionResult(**values)


@dataclass(frozen=True, eq=False)
class PartialSelection:
    """The outputs of ``select(..., outputs=...)``: the arrays asked for (as in
    :class:`SelectionResult`, bit for bit), None for the others, which were not computed.

    Attributes:
        outputs: the names of the outputs held, in :data:`OUTPUTS` order.
        n_services: the number of services.
        selected, formation, energy_j, reason, worst_fraction, min_reserve_j, drone_energy_j:
            as in :class:`SelectionResult`, or None when not asked for.
        assignment_rule: ``"fixed"`` or ``"best"``, as in :class:`SelectionResult`.
        assignment: with ``assignment_rule="best"``, the (services, drones) positions flown, as in
            :class:`SelectionResult` (always written with ``"best"``); else None.
        mode, objective, wind_scaling, formations, directions, fixed_*: as in
            :class:`SelectionResult` (Fixed's choice is always computed for Fixed).
    """

    outputs: tuple[OutputName, ...]
    n_services: int
    mode: Mode
    objective: Objective
    wind_scaling: Scaling
    formations: tuple[str, ...]
    directions: tuple[str, ...]
    selected: np.ndarray | None = None
    formation: np.ndarray | None = None
    energy_j: np.ndarray | None = None
    reason: np.ndarray | None = None
    worst_fraction: np.ndarray | None = None
    min_reserve_j: np.ndarray | None = None
    drone_energy_j: np.ndarray | None = None
    fixed_formation: int | None = None
    fixed_wind_speed: float | None = None
    fixed_wind_dir: int | None = None
    fixed_length_m: float | None = field(default=None, repr=False)
    assignment_rule: Assignment = "fixed"
    assignment: np.ndarray | None = field(default=None, repr=False)

    def __len__(self) -> int:
        return self.n_services

    def __repr__(self) -> str:
        return (f"PartialSelection(mode={self.mode!r}, objective={self.objective!r}, outputs={self.outputs!r}, "
                f"n_services={self.n_services})")
