"""Formation tables as data: per-drone drag (N) per formation and relative wind direction at a
reference wind speed, and an upwash/downwash power term (W) per formation or per drone.

``FormationTable.paper()`` is the paper's Tables 3 and 4 (Alkouz & Bouguettaya, MobiQuitous
2020). Users load their own tables from JSON or TOML with :meth:`FormationTable.load`.

File layout (JSON shown; TOML uses the same keys)::

    {
      "formations": ["column", "vee"],
      "directions": ["front", "right", "left"],
      "reference_wind_speed_mps": 9.35,
      "drone_speed_mps": 15.6,
      "drag_newton": {"column": {"front": [..n values..], "right": [...], "left": [...]},
                      "vee": {...}},
      "upwash_watt": {"column": 363.2, "vee": [..n values, per drone..]}
    }

``drag_newton`` and ``upwash_watt`` may also wrap that mapping in ``{"values": {...}}`` (the
layout of the paper's file). ``swarm_size`` is optional and checked against the drag rows.
A missing ``upwash_watt`` means no upwash term (0 W).
"""

from __future__ import annotations

import collections
import difflib
import functools
import json
import math
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any, Literal

import numpy as np

from .._input import real_array
from .._executor import content_token
from ..errors import InputError
from ..wind.scaling import Scaling, wind_factor

MAX_DRONES = 64

__all__ = ["FormationTable", "MAX_DRONES"]


def _names(field_name: str, value: Any) -> tuple[str, ...]:
    if isinstance(value, str) or not isinstance(value, Sequence) or len(value) == 0:
        raise InputError(f"{field_name}: expected a non-empty list of names, got {value!r}", arg=field_name)
    out = []
    seen: set[str] = set()
    for i, v in enumerate(value):
        if not isinstance(v, str) or not v:
            raise InputError(f"{field_name}[{i}]: expected a non-empty string, got {v!r}", arg=field_name, index=i)
        if v in seen:
            raise InputError(f"{field_name}: duplicate name {v!r} at index {i}", arg=field_name)
        seen.add(v)
        out.append(v)
    if len(out) > 127:
        raise InputError(f"{field_name}: at most 127 names are supported, got {len(out)}", arg=field_name)
    return tuple(out)


def _positive(field_name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InputError(f"{field_name}: expected a number, got {value!r}", arg=field_name)
    v = float(value)
    if not (math.isfinite(v) and v > 0):
        raise InputError(f"{field_name}: must be finite and > 0, got {value!r}", arg=field_name)
    return v


TABLE_KEYS = frozenset({"formations", "directions", "swarm_size", "reference_wind_speed_mps", "reference_wind_beaufort",
                        "drone_speed_mps", "drag_newton", "upwash_watt", "avg_power_watt_drag_and_upwash",
                        "avg_drag_newton_as_printed", "source", "drone", "license", "doc"})
"""The keys a formation table file may have (any other is an error naming the closest)."""


def _suggest(key: Any, names: Any) -> str:
    """`` (did you mean 'x'?)`` for the closest of ``names``, or nothing."""
    close = difflib.get_close_matches(str(key), [str(n) for n in names], n=1, cutoff=0.6)
    return f" {key!r} (did you mean {close[0]!r}?)" if close else f" {key!r}"


def _unwrap(block: Any, field_name: str) -> Mapping[str, Any]:
    if not isinstance(block, Mapping):
        raise InputError(f"{field_name}: expected a mapping of formation -> values, got {type(block).__name__}", arg=field_name)
    if "values" in block and isinstance(block["values"], Mapping):
        for k in block:
            if k not in ("values", "doc"):
                raise InputError(f"{field_name}: unknown key{_suggest(k, ('values', 'doc'))} beside 'values'", arg=field_name)
        return block["values"]
    return {k: v for k, v in block.items() if k != "doc"}


def _row(field_name: str, value: Any, n: int | None, n_from: str = "swarm_size") -> list[float]:
    if isinstance(value, (str, bytes)) or not isinstance(value, Sequence):
        raise InputError(f"{field_name}: expected a list of numbers, got {value!r}", arg=field_name)
    if n is not None and len(value) != n:
        raise InputError(f"{field_name}: expected {n} values (one per drone, as {n_from}), got {len(value)}", arg=field_name)
    out = []
    for i, v in enumerate(value):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(float(v)):
            raise InputError(f"{field_name}[{i}]: expected a finite number, got {v!r}", arg=field_name, index=i)
        out.append(float(v))
    return out


@dataclass(frozen=True, eq=False)
class FormationTable:
    """Drag per formation, direction and drone at a reference wind, plus the upwash term.

    Attributes:
        formations: formation names, in code order (``result.formation`` indexes this).
        directions: relative wind direction names, in code order (``wind_dir`` indexes this).
        drag_n: array (formations, directions, drones), drag force (N) at the reference wind.
        upwash_w: array (formations, drones), upwash/downwash power term (W), negative = saving.
        reference_wind_speed_mps: wind speed the drag was measured at (m/s).
        drone_speed_mps: drone air speed the drag was measured at (m/s); power = drag x speed.
        source: where the table came from.
        printed_power_w: optional (formations, directions) average power as printed (the paper's
            Table 4), for comparison only.
    """

    formations: tuple[str, ...]
    directions: tuple[str, ...]
    drag_n: np.ndarray
    upwash_w: np.ndarray
    reference_wind_speed_mps: float = 9.35
    drone_speed_mps: float = 15.6
    source: str = ""
    printed_power_w: np.ndarray | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        formations = _names("formations", self.formations)
        directions = _names("directions", self.directions)
        object.__setattr__(self, "formations", formations)
        object.__setattr__(self, "directions", directions)
        ref_w = _positive("reference_wind_speed_mps", self.reference_wind_speed_mps)
        v = _positive("drone_speed_mps", self.drone_speed_mps)
        object.__setattr__(self, "reference_wind_speed_mps", ref_w)
        object.__setattr__(self, "drone_speed_mps", v)
        drag = real_array("drag_n", self.drag_n)
        if drag.ndim != 3 or drag.shape[:2] != (len(formations), len(directions)):
            raise InputError(
                f"drag_n: expected shape (formations={len(formations)}, directions={len(directions)}, drones), got {drag.shape}", arg="drag_n")
        n = drag.shape[2]
        if not 1 <= n <= MAX_DRONES:
            raise InputError(f"drag_n: swarm size must be 1 to {MAX_DRONES} drones, got {n}", arg="drag_n")
        up = real_array("upwash_w", self.upwash_w)
        if up.ndim == 1 and up.shape == (len(formations),):
            up = np.repeat(up[:, None], n, axis=1)
        if up.shape != (len(formations), n):
            raise InputError(f"upwash_w: expected shape (formations={len(formations)},) or ({len(formations)}, {n}), got {up.shape}", arg="upwash_w")
        for name, arr in (("drag_n", drag), ("upwash_w", up)):
            bad = np.argwhere(~np.isfinite(arr))
            if len(bad):
                raise InputError(f"{self._where(name, bad[0])}: must be finite, got {arr[tuple(bad[0])]}", arg=name)
        bad = np.argwhere(drag < 0)
        if len(bad):
            raise InputError(f"{self._where('drag_n', bad[0], formations, directions)}: drag must be >= 0 N, got {drag[tuple(bad[0])]}",
                             arg="drag_n")
        aero = drag * v + up[:, None, :]
        bad = np.argwhere(aero < 0)
        if len(bad):
            f, d, i = bad[0]
            raise InputError(
                f"upwash_w[{formations[f]!r}]: drone {i} in wind {directions[d]!r} has aerodynamic power "
                f"drag x speed + upwash = {aero[f, d, i]:.6g} W < 0; the model scales this term with wind "
                "speed, so it must be >= 0", arg="upwash_w")
        drag.setflags(write=False)
        up.setflags(write=False)
        object.__setattr__(self, "drag_n", drag)
        object.__setattr__(self, "upwash_w", up)
        if self.printed_power_w is not None:
            p = real_array("printed_power_w", self.printed_power_w)
            if p.shape != (len(formations), len(directions)):
                raise InputError(f"printed_power_w: expected shape {(len(formations), len(directions))}, got {p.shape}", arg="printed_power_w")
            p.setflags(write=False)
            object.__setattr__(self, "printed_power_w", p)

    def _where(self, name: str, idx: Any, formations: Sequence[str] | None = None, directions: Sequence[str] | None = None) -> str:
        formations = formations or self.formations
        directions = directions or self.directions
        idx = [int(i) for i in idx]
        if name == "drag_n":
            return f"drag_n[{formations[idx[0]]!r}][{directions[idx[1]]!r}][{idx[2]}]"
        return f"upwash_w[{formations[idx[0]]!r}][{idx[1]}]"

    # ------------------------------------------------------------------ loading
    @classmethod
    def paper(cls) -> FormationTable:
        """The paper's Tables 3 and 4 (5 drones, 9.35 m/s wind, 15.6 m/s drone speed), with the
        upwash terms derived from Table 4 (``docs/model.md``, "Formation table"). Loaded once; tables are immutable."""
        return _paper_table()

    @classmethod
    def load(cls, path: str | Path) -> FormationTable:
        """Loads a table from a ``.json`` or ``.toml`` file."""
        p = Path(path)
        if not p.is_file():
            raise FileNotFoundError(f"formation table not found: {p}")
        suffix = p.suffix.lower()
        if suffix not in (".json", ".toml"):
            raise InputError(f"path: expected a .json or .toml file, got {p.name!r}", arg="path")
        kind = suffix[1:].upper()
        try:
            text = p.read_bytes().decode("utf-8")
        except UnicodeDecodeError as e:
            raise InputError(f"formation table {p}: is not UTF-8 text (byte {e.object[e.start:e.start + 1]!r} at offset "
                             f"{e.start})", arg="path") from None
        if not text.strip():
            raise InputError(f"formation table {p}: is empty, expected a {kind} table", arg="path")
        try:
            data = json.loads(text) if suffix == ".json" else tomllib.loads(text)
        except (json.JSONDecodeError, tomllib.TOMLDecodeError) as e:
            raise InputError(f"formation table {p}: is not valid {kind} ({e})", arg="path") from None
        except RecursionError:
            raise InputError(f"formation table {p}: is nested too deeply to be a formation table", arg="path") from None
        try:
            return cls.from_dict(data, source=str(p))
        except InputError as e:
            raise InputError(f"formation table {p}: {e}", arg=e.arg, index=e.index) from None

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], *, source: str = "") -> FormationTable:
        """Builds a table from the file layout described in the module docstring."""
        if not isinstance(data, Mapping):
            raise InputError(f"table: expected a mapping, got {type(data).__name__}", arg="table")
        for key in data:
            if key not in TABLE_KEYS:
                raise InputError(f"{key}: unknown key{_suggest(key, TABLE_KEYS)}; the keys of a formation table are "
                                 f"{', '.join(sorted(TABLE_KEYS))}", arg=str(key))
        for key in ("formations", "directions", "drag_newton"):
            if key not in data:
                raise InputError(f"{key}: missing (required field)", arg=key)
        formations = _names("formations", data["formations"])
        directions = _names("directions", data["directions"])
        size = data.get("swarm_size")
        if size is not None and (isinstance(size, bool) or not isinstance(size, int) or not 1 <= size <= MAX_DRONES):
            raise InputError(f"swarm_size: expected an integer 1 to {MAX_DRONES}, got {size!r}", arg="swarm_size")
        drag_block = _unwrap(data["drag_newton"], "drag_newton")
        for k in drag_block:
            if k not in formations:
                raise InputError(f"drag_newton: unknown formation{_suggest(k, formations)} (not in formations)",
                                 arg="drag_newton")
        n: int | None = size
        n_from = "swarm_size"
        if n is None:  # the swarm size most drag rows have, so that a short row is blamed, not its neighbours
            rows_n = [(f"drag_newton.{f}.{d}", len(r)) for f in formations if isinstance(drag_block.get(f), Mapping)
                      for d in directions if isinstance(r := drag_block[f].get(d), Sequence) and not isinstance(r, (str, bytes))]
            if rows_n:
                n = collections.Counter(k for _, k in rows_n).most_common(1)[0][0]
                n_from = next(name for name, k in rows_n if k == n)
        drag = []
        for f in formations:
            if f not in drag_block:
                raise InputError(f"drag_newton: missing formation {f!r}", arg="drag_newton")
            per_dir = drag_block[f]
            if not isinstance(per_dir, Mapping):
                raise InputError(f"drag_newton.{f}: expected a mapping of direction -> drag list", arg="drag_newton")
            for k in per_dir:
                if k not in directions:
                    raise InputError(f"drag_newton.{f}: unknown direction{_suggest(k, directions)} (not in directions)",
                                     arg="drag_newton")
            rows = []
            for d in directions:
                if d not in per_dir:
                    raise InputError(f"drag_newton.{f}: missing direction {d!r}", arg="drag_newton")
                row = _row(f"drag_newton.{f}.{d}", per_dir[d], n, n_from)
                if n is None:
                    n, n_from = len(row), f"drag_newton.{f}.{d}"
                for i, x in enumerate(row):
                    if x < 0:
                        raise InputError(f"drag_newton.{f}.{d}[{i}]: drag must be >= 0 N, got {x}", arg="drag_newton")
                rows.append(row)
            drag.append(rows)
        assert n is not None
        if not 1 <= n <= MAX_DRONES:
            raise InputError(f"drag_newton: swarm size must be 1 to {MAX_DRONES} drones, got {n}", arg="drag_newton")
        up_block = _unwrap(data.get("upwash_watt", {}), "upwash_watt")
        upwash = []
        for k in up_block:
            if k not in formations:
                raise InputError(f"upwash_watt: unknown formation{_suggest(k, formations)} (not in formations)",
                                 arg="upwash_watt")
        for f in formations:
            u = up_block.get(f, 0.0)
            if isinstance(u, (int, float)) and not isinstance(u, bool):
                if not math.isfinite(float(u)):
                    raise InputError(f"upwash_watt.{f}: expected a finite number, got {u!r}", arg="upwash_watt")
                upwash.append([float(u)] * n)
            else:
                upwash.append(_row(f"upwash_watt.{f}", u, n, n_from))
        printed = None
        pp = data.get("avg_power_watt_drag_and_upwash")
        if isinstance(pp, Mapping):
            vals = _unwrap(pp, "avg_power_watt_drag_and_upwash")
            if all(f in vals for f in formations):
                printed = [_row(f"avg_power_watt_drag_and_upwash.{f}", vals[f], len(directions)) for f in formations]
        return cls(
            formations=formations,
            directions=directions,
            drag_n=np.array(drag),
            upwash_w=np.array(upwash),
            reference_wind_speed_mps=data.get("reference_wind_speed_mps", 9.35),
            drone_speed_mps=data.get("drone_speed_mps", 15.6),
            source=source or str(data.get("source", "")),
            printed_power_w=None if printed is None else np.array(printed),
        )

    def to_dict(self) -> dict[str, Any]:
        """The table in the file layout (round-trips through :meth:`from_dict`)."""
        return {
            "formations": list(self.formations),
            "directions": list(self.directions),
            "swarm_size": self.n_drones,
            "reference_wind_speed_mps": self.reference_wind_speed_mps,
            "drone_speed_mps": self.drone_speed_mps,
            "drag_newton": {
                f: {d: self.drag_n[i, j].tolist() for j, d in enumerate(self.directions)}
                for i, f in enumerate(self.formations)
            },
            "upwash_watt": {f: self.upwash_w[i].tolist() for i, f in enumerate(self.formations)},
        }

    # ------------------------------------------------------------------ queries
    @property
    def n_drones(self) -> int:
        """Swarm size the table describes."""
        return int(self.drag_n.shape[2])

    def formation_index(self, formation: str | int) -> int:
        """Code of a formation given by name or code."""
        return self._index("formation", formation, self.formations)

    def direction_index(self, direction: str | int) -> int:
        """Code of a relative wind direction given by name or code."""
        return self._index("direction", direction, self.directions)

    @staticmethod
    def _index(arg: str, key: str | int, names: tuple[str, ...]) -> int:
        if isinstance(key, str):
            if key not in names:
                raise InputError(f"{arg}: unknown name {key!r}; expected one of {names}", arg=arg)
            return names.index(key)
        if isinstance(key, (int, np.integer)) and not isinstance(key, bool) and 0 <= int(key) < len(names):
            return int(key)
        raise InputError(f"{arg}: expected a name in {names} or a code 0..{len(names) - 1}, got {key!r}", arg=arg)

    @property
    def aero_power_w(self) -> np.ndarray:
        """Per-drone aerodynamic power at the reference wind, ``drag x drone speed + upwash`` (W),
        shape (formations, directions, drones)."""
        out: np.ndarray = self.drag_n * self.drone_speed_mps + self.upwash_w[:, None, :]
        return out

    def drone_power(
        self, formation: str | int, direction: str | int, wind_speed_mps: float | None = None, *, scaling: Scaling = "paper"
    ) -> np.ndarray:
        """Per-drone aerodynamic power (W) in a formation and relative wind direction, at a wind
        speed (m/s; default: the reference speed). Excludes the base flight power."""
        f = self.formation_index(formation)
        d = self.direction_index(direction)
        if wind_speed_mps is not None and (isinstance(wind_speed_mps, (bool, np.bool_))
                                           or not isinstance(wind_speed_mps, (int, float, np.integer, np.floating))):
            raise TypeError(f"wind_speed_mps: expected a real number (m/s), got {type(wind_speed_mps).__name__}")
        w = self.reference_wind_speed_mps if wind_speed_mps is None else float(wind_speed_mps)
        if not (math.isfinite(w) and w >= 0):
            raise InputError(f"wind_speed_mps: must be finite and >= 0, got {wind_speed_mps!r}", arg="wind_speed_mps")
        s = wind_factor(w, scaling=scaling, reference_wind_speed_mps=self.reference_wind_speed_mps)
        out: np.ndarray = s * self.aero_power_w[f, d]
        return out

    def swarm_power(
        self, formation: str | int, direction: str | int, wind_speed_mps: float | None = None, *, scaling: Scaling = "paper"
    ) -> float:
        """Average per-drone aerodynamic power (W), drag and upwash/downwash: Table 4's quantity.
        At 9.35 m/s on the paper's table this gives Table 4."""
        return float(np.mean(self.drone_power(formation, direction, wind_speed_mps, scaling=scaling)))

    def power_table(self, wind_speed_mps: float | None = None, *, scaling: Scaling = "paper") -> np.ndarray:
        """Average per-drone aerodynamic power (W) for every formation (rows) and direction."""
        return np.array([[self.swarm_power(f, d, wind_speed_mps, scaling=scaling) for d in self.directions] for f in self.formations])

    def best_formation(self, direction: str | int, *, objective: Literal["energy", "reserve"] = "energy") -> str:
        """Best formation for a relative wind direction with the default swarm (full equal
        batteries, equal payloads): least mean power (``"energy"``) or least worst-drone power
        (``"reserve"``). Ties go to the first formation."""
        d = self.direction_index(direction)
        p = self.aero_power_w[:, d, :]
        if objective == "energy":
            score = p.mean(axis=1)
        elif objective == "reserve":
            score = p.max(axis=1)
        else:
            raise InputError(f"objective: expected 'energy' or 'reserve', got {objective!r}", arg="objective")
        return self.formations[int(np.argmin(score))]

    def __reduce__(self) -> tuple[Any, ...]:
        """Pickles as its arrays (checked again on the other side); the paper's table comes back as
        the one shared :meth:`paper` table."""
        if self is _paper_table():
            return (_paper_table, ())
        return (FormationTable, (self.formations, self.directions, self.drag_n, self.upwash_w,
                                 self.reference_wind_speed_mps, self.drone_speed_mps, self.source,
                                 self.printed_power_w))

    def token(self) -> str:
        """A content token (hex digest): equal tables have equal tokens in every process."""
        return content_token("FormationTable", self.formations, self.directions, self.drag_n, self.upwash_w,
                             self.reference_wind_speed_mps, self.drone_speed_mps)

    def __repr__(self) -> str:
        return (
            f"FormationTable(formations={self.formations}, directions={self.directions}, drones={self.n_drones}, "
            f"reference_wind_speed_mps={self.reference_wind_speed_mps}, drone_speed_mps={self.drone_speed_mps}, "
            f"source={self.source!r})"
        )


@functools.cache
def _paper_table() -> FormationTable:
    text = resources.files("sdaas_fast").joinpath("data/alkouz2020.json").read_text(encoding="utf-8")
    return FormationTable.from_dict(json.loads(text), source="alkouz2020 (package data)")
