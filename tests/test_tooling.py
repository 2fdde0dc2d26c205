"""The package as users meet it: the demo runs, the stubs match the compiled module, and the
package type-checks under mypy --strict."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_demo_runs() -> None:
    out = subprocess.run([sys.executable, "-m", "sdaas_fast", "--services", "20000"], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert "Table 4" in out.stdout
    assert "energy   (least swarm energy): front -> vee, right -> diamond, left -> diamond" in out.stdout
    assert "reserve  (largest worst-drone reserve): front -> vee, right -> echelon, left -> echelon" in out.stdout
    assert "20,000 random services" in out.stdout and "adaptive:" in out.stdout


def test_demo_help_and_bad_argument() -> None:
    out = subprocess.run([sys.executable, "-m", "sdaas_fast", "--help"], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0 and "--services" in out.stdout
    out = subprocess.run([sys.executable, "-m", "sdaas_fast", "--services", "-3"], capture_output=True, text=True, timeout=60)
    assert out.returncode == 2 and "--services must be >= 0" in out.stderr and "Traceback" not in out.stderr


def test_stubs_match_compiled_module(tmp_path: Path) -> None:
    pytest.importorskip("mypy")
    out = subprocess.run([sys.executable, "-m", "mypy.stubtest", "sdaas_fast._core"], capture_output=True, text=True,
                         cwd=tmp_path, timeout=300)
    assert out.returncode == 0, out.stdout + out.stderr


def test_package_type_checks(tmp_path: Path) -> None:
    pytest.importorskip("mypy")
    src = ROOT / "python" / "sdaas_fast"
    if not src.is_dir():
        pytest.skip("no source tree")
    out = subprocess.run([sys.executable, "-m", "mypy", "--strict", "--cache-dir", str(tmp_path / "cache"), str(src)],
                         capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert out.returncode == 0, out.stdout + out.stderr


def test_py_typed_and_stub_are_installed() -> None:
    import sdaas_fast

    pkg = Path(sdaas_fast.__file__).parent
    assert (pkg / "py.typed").is_file()
    assert (pkg / "_core.pyi").is_file()
