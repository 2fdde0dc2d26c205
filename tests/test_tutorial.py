"""docs/tutorial.md runs as written: its Python blocks, in order, in a folder holding the OSM
extract; the map it draws is a real picture of the right size."""

from __future__ import annotations

import json
import os
import re
import shutil
import struct
import zlib
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
TUTORIAL = ROOT / "docs" / "tutorial.md"
OSM = ROOT / "tests" / "data" / "osm" / "west_oakland.osm.bz2"


def _png_pixels(path: Path) -> tuple[int, int, np.ndarray]:
    """Width, height and RGB(A) pixels of an 8-bit PNG, decoded with zlib (no Pillow needed)."""
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    pos, idat, w = 8, b"", 0
    h = ctype = 0
    while pos < len(data):
        n, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + n]
        if kind == b"IHDR":
            w, h, depth, ctype = struct.unpack(">IIBB", body[:10])
            assert depth == 8
        elif kind == b"IDAT":
            idat += body
        pos += 12 + n
    ch = {2: 3, 6: 4}[ctype]
    raw = zlib.decompress(idat)
    stride = w * ch
    img = np.zeros((h, stride), dtype=np.int64)
    prev = np.zeros(stride, dtype=np.int64)
    for y in range(h):
        f = raw[y * (stride + 1)]
        line = np.frombuffer(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)], dtype=np.uint8).astype(np.int64)
        out = np.zeros(stride, dtype=np.int64)
        for x in range(stride):
            a = out[x - ch] if x >= ch else 0
            b = prev[x]
            c = prev[x - ch] if x >= ch else 0
            if f == 0:
                p = 0
            elif f == 1:
                p = a
            elif f == 2:
                p = b
            elif f == 3:
                p = (a + b) // 2
            else:
                pa, pb, pc = abs(b - c), abs(a - c), abs(a + b - 2 * c)
                p = a if pa <= pb and pa <= pc else b if pb <= pc else c
            out[x] = (line[x] + p) & 0xFF
        img[y] = out
        prev = out
    return w, h, img.reshape(h, w, ch)


def test_the_tutorial_runs_as_written(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    pytest.importorskip("osmnx")
    pytest.importorskip("matplotlib")
    blocks = re.findall(r"```python\n(.*?)```", TUTORIAL.read_text(encoding="utf-8"), re.S)
    assert len(blocks) >= 6
    shutil.copy(OSM, tmp_path / OSM.name)
    here = os.getcwd()
    os.chdir(tmp_path)
    try:
        ns: dict[str, object] = {"__name__": "__tutorial__"}
        for k, code in enumerate(blocks):
            exec(compile(code, f"docs/tutorial.md block {k + 1}", "exec"), ns)
    finally:
        os.chdir(here)
    out = capsys.readouterr().out
    assert "refused: source: (40.7128, -74.006) is 4,116.8 km from the nearest node" in out
    assert "3 stations, 6 pads" in out and "wrote routes.png" in out
    batch = ns["batch"]
    assert len(batch) == 3 and all(r.feasible for r in batch)  # type: ignore[attr-defined]
    assert any(r.stops for r in batch)  # type: ignore[attr-defined]
    gj = json.loads((tmp_path / "routes.geojson").read_text())
    assert sum(f["geometry"]["type"] == "LineString" for f in gj["features"]) == 3
    assert len(json.loads((tmp_path / "services.geojson").read_text())["features"]) == 1644
    # the map: 8 x 8 inches at 100 dpi, and a picture, not a blank page
    w, h, px = _png_pixels(tmp_path / "routes.png")
    assert (w, h) == (800, 800)
    rgb = px[..., :3]
    white = np.all(rgb > 245, axis=-1)
    assert 0.02 < 1 - white.mean() < 0.6  # network, routes and legend, on a mostly white page
    colours = {tuple(c) for c in rgb[~white][:: 7].tolist()}
    assert len(colours) > 50  # many colours: grey streets, coloured routes, markers, text
    blue = (rgb[..., 2] > 150) & (rgb[..., 0] < 80) & (rgb[..., 1] < 160)  # the first route, #1f77b4
    assert blue.sum() > 300
