"""The README's Python examples run as written, in order, on the shipped data: a newcomer who
copies them gets no error (and the 0.1 forms they replace raise errors naming these calls;
see tests/test_api_0_2.py)."""

from __future__ import annotations

import re
import warnings
from pathlib import Path

import pytest

README = Path(__file__).resolve().parents[1] / "README.md"

if not README.is_file():  # pragma: no cover - an installed wheel without the repository
    pytest.skip("no README beside the tests", allow_module_level=True)


def _blocks() -> list[str]:
    """The python blocks, but those after an ``<!-- illustrative: ... -->`` marker (they name the
    reader's own files; the tutorial runs the same steps on a shipped extract)."""
    found = re.findall(r"(<!-- illustrative:[^>]*-->\n)?```python\n(.*?)```", README.read_text(), re.S)
    return [code for marker, code in found if not marker]


def test_the_readme_has_python_examples() -> None:
    blocks = _blocks()
    assert len(blocks) >= 3
    text = "\n".join(blocks)
    for call in ("sf.datasets.resolve(", "sf.select(", "sf.io.write(", "sf.compose(", "sf.compose_many("):
        assert call in text, call


def test_the_readme_examples_run(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    pytest.importorskip("pyarrow")  # the quick start writes Parquet
    monkeypatch.chdir(tmp_path)
    ns: dict[str, object] = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the shipped network's loading notes
        for k, block in enumerate(_blocks()):
            exec(compile(block, f"README.md python block {k + 1}", "exec"), ns)
    import sdaas_fast as sf

    assert (tmp_path / "services.parquet").stat().st_size > 0
    res, sky = ns["res"], ns["sky"]
    assert isinstance(res, sf.SelectionResult) and isinstance(sky, sf.Skyway)
    route = ns["route"]
    assert isinstance(route, sf.Route) and route.feasible
    assert len(ns["routes"]) == 2  # type: ignore[arg-type]
